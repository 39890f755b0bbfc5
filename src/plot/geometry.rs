//! The geometry of a plot: which 2-D plane is drawn (axes, agents), which regions the
//! specs mention, and each region's polygons in that plane.
//!
//! Regions are conjunctions of linear half-planes (after negation normal form and a
//! disjunctive normal form, each disjunct a cell). A cell is clipped to the view
//! rectangle **exactly** (Sutherland–Hodgman over rationals); only the final vertices
//! become `f64`, for drawing. Nothing here decides anything about a plan.

use std::collections::{BTreeMap, BTreeSet};

use num_traits::{ToPrimitive, Zero};

use crate::problem::Problem;
use crate::rational::{rational_from_f64, Rat};
use crate::stl::{self, Core, Formula, Kind, Scope};

/// One axis of the plot: time or a state coordinate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Axis {
    /// The time step `t` (for one-dimensional problems, `--axes t,x`).
    Time,
    /// A state coordinate, by index.
    State(usize),
}

/// Who moves a group of state coordinates (through `B_L`, `B_F` and `A`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Controller {
    /// Only the leader's inputs reach it.
    Leader,
    /// Only the follower's inputs reach it.
    Follower,
    /// Both players' inputs reach it.
    Both,
    /// Neither (it moves by the drift alone).
    Neither,
}

impl Controller {
    pub(crate) fn as_str(self) -> &'static str {
        match self {
            Controller::Leader => "leader",
            Controller::Follower => "follower",
            Controller::Both => "leader and follower",
            Controller::Neither => "no player",
        }
    }
}

/// One point mass drawn in the plane: its two coordinates and who moves it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Agent {
    /// E.g. `1` for `(x1, y1)`; empty when there is a single agent.
    pub key: String,
    /// Horizontal and vertical coordinate.
    pub axes: [Axis; 2],
    /// Who moves it.
    pub controller: Controller,
}

/// The projection: the chosen axes and every agent drawn in them.
#[derive(Debug, Clone)]
pub(crate) struct Plane {
    /// One or more agents (several when the state holds `x1, y1, x2, y2, …`).
    pub agents: Vec<Agent>,
}

/// Whether a state name looks like a position coordinate (`x`, `y`, `z`, `px`, `x1`,
/// `pos_y`, `r2_x`, …) rather than a velocity or another quantity.
pub(crate) fn position_like(name: &str) -> bool {
    let base = name
        .trim_end_matches(|c: char| c.is_ascii_digit() || c == '_')
        .to_ascii_lowercase();
    matches!(
        base.as_str(),
        "x" | "y" | "z" | "px" | "py" | "pz" | "posx" | "posy" | "posz" | "pos_x" | "pos_y"
    ) || base.ends_with("_x")
        || base.ends_with("_y")
        || base.ends_with("_z")
}

/// The default axes: the first two position-like state names, else the first two
/// states, else (one state) time and that state.
pub(crate) fn default_axes(p: &Problem) -> [String; 2] {
    let pos: Vec<&String> = p.state.iter().filter(|n| position_like(n)).collect();
    if pos.len() >= 2 {
        [pos[0].clone(), pos[1].clone()]
    } else if p.state.len() >= 2 {
        [p.state[0].clone(), p.state[1].clone()]
    } else {
        ["t".to_string(), p.state[0].clone()]
    }
}

/// Which state coordinates each player's inputs reach (directly or through `A`).
fn reach(p: &Problem) -> (Vec<bool>, Vec<bool>) {
    let n = p.n();
    let closure = |b: &nalgebra::DMatrix<Rat>| {
        let mut hit: Vec<bool> = (0..n)
            .map(|i| (0..b.ncols()).any(|j| !b[(i, j)].is_zero()))
            .collect();
        loop {
            let mut changed = false;
            for i in 0..n {
                if !hit[i] && (0..n).any(|j| hit[j] && !p.a[(i, j)].is_zero()) {
                    hit[i] = true;
                    changed = true;
                }
            }
            if !changed {
                return hit;
            }
        }
    };
    (closure(&p.b_leader), closure(&p.b_follower))
}

fn controller(p: &Problem, axes: &[Axis; 2]) -> Controller {
    let (l, f) = reach(p);
    let idx = axes.iter().filter_map(|a| match a {
        Axis::State(i) => Some(*i),
        Axis::Time => None,
    });
    let (mut by_l, mut by_f) = (false, false);
    for i in idx {
        by_l |= l[i];
        by_f |= f[i];
    }
    match (by_l, by_f) {
        (true, true) => Controller::Both,
        (true, false) => Controller::Leader,
        (false, true) => Controller::Follower,
        (false, false) => Controller::Neither,
    }
}

/// Resolves the axis names against the problem; finds the other agents (the same
/// names with another index, `x1, y1` → `x2, y2`, …). Errors name the problem's states.
pub(crate) fn plane(p: &Problem, names: &[String; 2]) -> Result<Plane, String> {
    let find = |n: &str| -> Result<Axis, String> {
        if let Some(i) = p.state.iter().position(|s| s == n) {
            Ok(Axis::State(i))
        } else if n == "t" {
            Ok(Axis::Time)
        } else {
            Err(format!(
                "unknown axis `{n}`: the state variables are {} (or `t` for time)",
                p.state.join(", ")
            ))
        }
    };
    let axes = [find(&names[0])?, find(&names[1])?];
    if axes[0] == axes[1] {
        return Err(format!(
            "the two axes must differ, found `{}` twice",
            names[0]
        ));
    }
    let agent = |key: String, axes: [Axis; 2]| Agent {
        key,
        controller: controller(p, &axes),
        axes,
    };
    let (Axis::State(_), Axis::State(_)) = (axes[0], axes[1]) else {
        return Ok(Plane {
            agents: vec![agent(String::new(), axes)],
        });
    };
    // `a = pre + P + suf`, `b = pre + Q + suf`: other agents are `pre' + P + suf'`,
    // `pre' + Q + suf'` with the same shape of key (digits where the chosen one has digits).
    let (a, b) = (&names[0], &names[1]);
    let pre = a.chars().zip(b.chars()).take_while(|(x, y)| x == y).count();
    let suf = a[pre..]
        .chars()
        .rev()
        .zip(b[pre..].chars().rev())
        .take_while(|(x, y)| x == y)
        .count();
    let (ma, mb) = (&a[pre..a.len() - suf], &b[pre..b.len() - suf]);
    let key = format!("{}{}", &a[..pre], &a[a.len() - suf..]);
    let digits = |s: &str| !s.is_empty() && s.chars().all(|c| c.is_ascii_digit() || c == '_');
    if ma.is_empty() || mb.is_empty() || !digits(&key) {
        return Ok(Plane {
            agents: vec![agent(String::new(), axes)],
        });
    }
    let mut agents = Vec::new();
    let mut seen = BTreeSet::new();
    for (i, s) in p.state.iter().enumerate() {
        for (at, _) in s.match_indices(ma) {
            let (pre2, suf2) = (&s[..at], &s[at + ma.len()..]);
            let k = format!("{pre2}{suf2}");
            if !digits(&k) || seen.contains(&k) {
                continue;
            }
            let other = format!("{pre2}{mb}{suf2}");
            if let Some(j) = p.state.iter().position(|t| t == &other) {
                seen.insert(k.clone());
                agents.push(agent(k, [Axis::State(i), Axis::State(j)]));
            }
        }
    }
    // The chosen agent first.
    if let Some(pos) = agents.iter().position(|g| g.axes == axes) {
        let chosen = agents.remove(pos);
        agents.insert(0, chosen);
    }
    if agents.len() <= 1 {
        agents = vec![agent(String::new(), axes)];
    }
    Ok(Plane { agents })
}

/// Which specs mention a region.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) struct Owners {
    pub leader: bool,
    pub follower: bool,
}

/// A region mentioned by a spec: a named region or an inline state formula.
#[derive(Debug, Clone)]
pub(crate) struct RegionRef {
    /// The region's name, or the formula's text for an inline one.
    pub label: String,
    /// Whether it is a named region of the problem file.
    pub named: bool,
    /// Its formula, resolved.
    pub core: Core,
    /// Which specs mention it.
    pub owners: Owners,
}

fn temporal_free(f: &Formula, scope: &Scope, depth: usize) -> bool {
    temporal_free_in(f, scope, depth, &mut BTreeMap::new())
}

/// [`temporal_free`], each region's answer found once (`known`): regions named by
/// regions would otherwise be walked once per path to them, exponentially many.
fn temporal_free_in(
    f: &Formula,
    scope: &Scope,
    depth: usize,
    known: &mut BTreeMap<String, bool>,
) -> bool {
    match &f.kind {
        Kind::Eventually(..) | Kind::Always(..) | Kind::Until(..) | Kind::Release(..) => false,
        Kind::Region(name) => {
            if let Some(&k) = known.get(name) {
                return k;
            }
            let k = match scope.regions.get(name) {
                Some(body) if depth < 64 => temporal_free_in(body, scope, depth + 1, known),
                _ => false,
            };
            known.insert(name.clone(), k);
            k
        }
        _ => f
            .children()
            .iter()
            .all(|c| temporal_free_in(c, scope, depth, known)),
    }
}

fn mentions_region(f: &Formula) -> bool {
    matches!(f.kind, Kind::Region(_)) || f.children().iter().any(|c| mentions_region(c))
}

/// The regions a spec mentions, in order of first mention, merged into `out`: every
/// maximal state (temporal-free) sub-formula — a named region, or an inline formula
/// over the state (a formula combining region names is split into them). A region
/// under a negation is drawn as written (the obstacle, not its complement).
pub(crate) fn spec_regions(
    p: &Problem,
    f: &Formula,
    leader: bool,
    out: &mut Vec<RegionRef>,
) -> Result<(), String> {
    let scope = p.scope();
    collect(f, &scope, leader, out, 0, &mut BTreeSet::new())
}

fn collect(
    f: &Formula,
    scope: &Scope,
    leader: bool,
    out: &mut Vec<RegionRef>,
    depth: usize,
    // the regions whose formulas were walked: walked again they add nothing
    walked: &mut BTreeSet<String>,
) -> Result<(), String> {
    if depth > 64 {
        return Ok(());
    }
    let mut push = |label: String, named: bool, g: &Formula| -> Result<(), String> {
        let core = stl::resolve(g, scope).map_err(|e| e.kind.to_string())?;
        let r = match out.iter_mut().find(|r| r.label == label) {
            Some(r) => r,
            None => {
                out.push(RegionRef {
                    label,
                    named,
                    core,
                    owners: Owners::default(),
                });
                out.last_mut().expect("just pushed")
            }
        };
        if leader {
            r.owners.leader = true;
        } else {
            r.owners.follower = true;
        }
        Ok(())
    };
    match &f.kind {
        Kind::True | Kind::False => Ok(()),
        Kind::Region(name) => {
            let body = scope.regions.get(name).ok_or("unknown region")?;
            if temporal_free(body, scope, depth) {
                push(name.clone(), true, f)
            } else if walked.insert(name.clone()) {
                collect(body, scope, leader, out, depth + 1, walked)
            } else {
                Ok(())
            }
        }
        Kind::Atom { .. } | Kind::In { .. } => push(stl::print(f), false, f),
        Kind::Not(g) => collect(g, scope, leader, out, depth, walked),
        _ if temporal_free(f, scope, depth) && !mentions_region(f) => push(stl::print(f), false, f),
        _ => {
            for c in f.children() {
                collect(c, scope, leader, out, depth, walked)?;
            }
            Ok(())
        }
    }
}

/// One linear atom `c·x + k ≥ 0` (or `> 0`).
type Atom = (stl::Affine, bool);

/// The disjunctive normal form of a temporal-free NNF formula: a list of cells, each a
/// conjunction of atoms. `None` when it has more than `cap` cells or temporal operators.
fn dnf(f: &Core, cap: usize) -> Option<Vec<Vec<Atom>>> {
    match f {
        Core::True => Some(vec![vec![]]),
        Core::False => Some(vec![]),
        Core::Atom { mu, strict } => Some(vec![vec![(mu.clone(), *strict)]]),
        Core::Shared(s) => dnf(s.core(), cap),
        Core::Or(fs) => {
            let mut out = Vec::new();
            for g in fs {
                out.extend(dnf(g, cap)?);
                if out.len() > cap {
                    return None;
                }
            }
            Some(out)
        }
        Core::And(fs) => {
            let mut out = vec![vec![]];
            for g in fs {
                let cells = dnf(g, cap)?;
                let mut next = Vec::new();
                for a in &out {
                    for b in &cells {
                        let mut c: Vec<Atom> = a.clone();
                        c.extend(b.iter().cloned());
                        next.push(c);
                    }
                }
                if next.len() > cap {
                    return None;
                }
                out = next;
            }
            Some(out)
        }
        _ => None,
    }
}

/// An exact point of the plane.
pub(crate) type Pt = (Rat, Rat);

/// `a·u + b·v + c ≥ 0` in the plane's coordinates.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct HalfPlane {
    pub a: Rat,
    pub b: Rat,
    pub c: Rat,
}

impl HalfPlane {
    fn at(&self, p: &Pt) -> Rat {
        &self.a * &p.0 + &self.b * &p.1 + &self.c
    }
}

/// Clips a convex polygon by a half-plane, exactly (Sutherland–Hodgman).
pub(crate) fn clip(poly: &[Pt], h: &HalfPlane) -> Vec<Pt> {
    let mut out: Vec<Pt> = Vec::new();
    let n = poly.len();
    for i in 0..n {
        let (p, q) = (&poly[i], &poly[(i + 1) % n]);
        let (vp, vq) = (h.at(p), h.at(q));
        let (ip, iq) = (vp >= Rat::zero(), vq >= Rat::zero());
        if ip {
            out.push(p.clone());
        }
        if ip != iq && vp != vq {
            let s = &vp / (&vp - &vq);
            let x = &p.0 + (&q.0 - &p.0) * &s;
            let y = &p.1 + (&q.1 - &p.1) * &s;
            out.push((x, y));
        }
    }
    out.dedup();
    while out.len() > 1 && out.first() == out.last() {
        out.pop();
    }
    out
}

/// Twice the signed area of a polygon.
pub(crate) fn area2(poly: &[Pt]) -> Rat {
    let n = poly.len();
    let mut s = Rat::zero();
    for i in 0..n {
        let (p, q) = (&poly[i], &poly[(i + 1) % n]);
        s += &p.0 * &q.1 - &q.0 * &p.1;
    }
    s
}

/// The view rectangle `[u0, u1] × [v0, v1]` as an exact polygon (counter-clockwise).
pub(crate) fn rect(view: [[f64; 2]; 2]) -> Vec<Pt> {
    let r = |x: f64| rational_from_f64(x).unwrap_or_else(Rat::zero);
    let ([u0, u1], [v0, v1]) = (view[0], view[1]);
    vec![
        (r(u0), r(v0)),
        (r(u1), r(v0)),
        (r(u1), r(v1)),
        (r(u0), r(v1)),
    ]
}

/// A region as drawn: its cells' polygons (f64, for drawing), the agent they belong to,
/// and what could not be drawn.
#[derive(Debug, Clone, Default)]
pub(crate) struct Projected {
    /// Index into [`Plane::agents`] (its coordinates are the region's).
    pub agent: usize,
    /// One polygon per non-empty cell, clipped to the view.
    pub polygons: Vec<Vec<(f64, f64)>>,
    /// State names whose constraints were ignored (not in the plane).
    pub ignored: BTreeSet<String>,
    /// Why nothing is drawn, if so.
    pub not_drawn: Option<String>,
}

/// Which agent an atom is about: `Ok(Some(k))` agent `k`, `Ok(None)` no agent
/// coordinate (a constraint on other states), `Err(())` coordinates of several agents or
/// a mix of plane and other coordinates.
fn atom_agent(mu: &stl::Affine, plane: &Plane) -> Result<Option<usize>, ()> {
    let used: Vec<usize> = (0..mu.coefs.len())
        .filter(|&i| !mu.coefs[i].is_zero())
        .collect();
    let owner = |i: usize| {
        plane
            .agents
            .iter()
            .position(|g| g.axes.contains(&Axis::State(i)))
    };
    let owners: BTreeSet<Option<usize>> = used.iter().map(|&i| owner(i)).collect();
    match owners.len() {
        0 => Ok(None),
        1 => Ok(*owners.iter().next().expect("one")),
        _ => Err(()),
    }
}

/// Projects a region onto the plane and clips each cell to `view`.
pub(crate) fn project(p: &Problem, plane: &Plane, r: &Core, view: [[f64; 2]; 2]) -> Projected {
    let mut out = Projected::default();
    let nnf = stl::nnf(r);
    let Some(cells) = dnf(nnf.core(), 64) else {
        out.not_drawn = Some("too many disjuncts to draw".into());
        return out;
    };
    let mut agent: Option<usize> = None;
    let mut planar: Vec<Vec<HalfPlane>> = Vec::new();
    for cell in &cells {
        let mut hs = Vec::new();
        let mut empty = false;
        for (mu, strict) in cell {
            match atom_agent(mu, plane) {
                Err(()) => {
                    let names: Vec<&str> = (0..mu.coefs.len())
                        .filter(|&i| !mu.coefs[i].is_zero())
                        .map(|i| p.state[i].as_str())
                        .collect();
                    out.not_drawn = Some(format!("relates {}", names.join(", ")));
                    return out;
                }
                Ok(None) if mu.is_constant() => {
                    let v = &mu.constant;
                    if v < &Rat::zero() || (*strict && v.is_zero()) {
                        empty = true;
                    }
                }
                Ok(None) => {
                    for (i, c) in mu.coefs.iter().enumerate() {
                        if !c.is_zero() {
                            out.ignored.insert(p.state[i].clone());
                        }
                    }
                }
                Ok(Some(k)) => {
                    if agent.is_some_and(|a| a != k) {
                        out.not_drawn = Some("its cells are about different agents".into());
                        return out;
                    }
                    agent = Some(k);
                    let coef = |ax: Axis| match ax {
                        Axis::State(i) => mu.coefs[i].clone(),
                        Axis::Time => Rat::zero(),
                    };
                    let axes = plane.agents[k].axes;
                    hs.push(HalfPlane {
                        a: coef(axes[0]),
                        b: coef(axes[1]),
                        c: mu.constant.clone(),
                    });
                }
            }
        }
        if !empty {
            planar.push(hs);
        }
    }
    let Some(k) = agent else {
        out.not_drawn = Some(if out.ignored.is_empty() {
            "constant".into()
        } else {
            format!(
                "only constrains {}",
                out.ignored.iter().cloned().collect::<Vec<_>>().join(", ")
            )
        });
        out.ignored.clear();
        return out;
    };
    out.agent = k;
    for hs in planar {
        let mut poly = rect(view);
        for h in &hs {
            poly = clip(&poly, h);
            if poly.len() < 3 {
                break;
            }
        }
        if poly.len() >= 3 && !area2(&poly).is_zero() {
            out.polygons.push(
                poly.iter()
                    .map(|(u, v)| (u.to_f64().unwrap_or(0.0), v.to_f64().unwrap_or(0.0)))
                    .collect(),
            );
        }
    }
    if out.polygons.is_empty() {
        out.not_drawn = Some("empty or degenerate in this view".into());
    }
    out
}

/// The workspace of the plane: the view clipped by the extra state constraints that
/// only involve the first agent's coordinates (`None` when there are none).
pub(crate) fn workspace(
    p: &Problem,
    plane: &Plane,
    view: [[f64; 2]; 2],
) -> Option<Vec<(f64, f64)>> {
    let mut poly = rect(view);
    let mut any = false;
    for c in &p.state_set.constraints {
        let mu = stl::Affine {
            coefs: c.coefs.clone(),
            constant: c.constant.clone(),
        };
        if atom_agent(&mu, plane) != Ok(Some(0)) {
            continue;
        }
        let coef = |ax: Axis| match ax {
            Axis::State(i) => mu.coefs[i].clone(),
            Axis::Time => Rat::zero(),
        };
        let axes = plane.agents[0].axes;
        poly = clip(
            &poly,
            &HalfPlane {
                a: coef(axes[0]),
                b: coef(axes[1]),
                c: mu.constant.clone(),
            },
        );
        any = true;
    }
    (any && poly.len() >= 3).then(|| {
        poly.iter()
            .map(|(u, v)| (u.to_f64().unwrap_or(0.0), v.to_f64().unwrap_or(0.0)))
            .collect()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rational::{int, rat};

    fn pt(x: i64, y: i64) -> Pt {
        (int(x), int(y))
    }

    #[test]
    fn clipping_is_exact() {
        let square = vec![pt(0, 0), pt(1, 0), pt(1, 1), pt(0, 1)];
        // u + v <= 1, i.e. -u - v + 1 >= 0: the lower-left triangle
        let h = HalfPlane {
            a: int(-1),
            b: int(-1),
            c: int(1),
        };
        let t = clip(&square, &h);
        assert_eq!(t, vec![pt(0, 0), pt(1, 0), pt(0, 1)]);
        assert_eq!(area2(&t), int(1));
        // 3u - 1 >= 0 cuts at u = 1/3 exactly
        let h = HalfPlane {
            a: int(3),
            b: int(0),
            c: int(-1),
        };
        let c = clip(&square, &h);
        assert!(c.contains(&(rat(1, 3), int(0))));
        assert_eq!(area2(&c), rat(4, 3));
        // the empty half-plane -1 >= 0
        let none = HalfPlane {
            a: int(0),
            b: int(0),
            c: int(-1),
        };
        assert!(clip(&square, &none).is_empty());
    }

    fn load(path: &str) -> Problem {
        Problem::load(std::path::Path::new(path)).expect("a shipped problem")
    }

    fn regions(p: &Problem) -> Vec<RegionRef> {
        let mut out = Vec::new();
        spec_regions(p, &p.leader.formula, true, &mut out).unwrap();
        spec_regions(p, &p.follower.formula, false, &mut out).unwrap();
        out
    }

    #[test]
    fn agents_of_the_multi_agent_case() {
        let p = load("problems/paper/multi_agent.toml");
        assert_eq!(default_axes(&p), ["x1".to_string(), "y1".to_string()]);
        let plane = plane(&p, &default_axes(&p)).unwrap();
        let keys: Vec<&str> = plane.agents.iter().map(|g| g.key.as_str()).collect();
        assert_eq!(keys, ["1", "2", "3"]);
        let who: Vec<Controller> = plane.agents.iter().map(|g| g.controller).collect();
        assert_eq!(
            who,
            [
                Controller::Leader,
                Controller::Follower,
                Controller::Follower
            ]
        );
        assert_eq!(plane.agents[2].axes, [Axis::State(4), Axis::State(5)]);
        // choosing agent 3's axes puts it first
        let third = plane_of(&p, "x3", "y3");
        assert_eq!(third.agents[0].key, "3");
        assert_eq!(third.agents.len(), 3);
    }

    fn plane_of(p: &Problem, a: &str, b: &str) -> Plane {
        plane(p, &[a.to_string(), b.to_string()]).unwrap()
    }

    #[test]
    fn double_integrator_axes_and_errors() {
        let p = load("problems/paper/double_integrator.toml");
        assert_eq!(default_axes(&p), ["x".to_string(), "y".to_string()]);
        let pl = plane_of(&p, "x", "y");
        assert_eq!(pl.agents.len(), 1);
        assert_eq!(pl.agents[0].controller, Controller::Both);
        let e = plane(&p, &["x".into(), "w".into()]).unwrap_err();
        assert!(
            e.contains("unknown axis `w`") && e.contains("x, vx, y, vy"),
            "{e}"
        );
        assert!(plane(&p, &["y".into(), "y".into()]).is_err());
    }

    #[test]
    fn regions_are_projected_exactly() {
        let p = load("problems/paper/multi_agent.toml");
        let rs = regions(&p);
        let names: Vec<&str> = rs.iter().map(|r| r.label.as_str()).collect();
        assert_eq!(names, ["A1", "A2", "A3", "D2", "D3", "B1", "B2", "C1"]);
        assert!(rs[0].owners.leader && !rs[0].owners.follower);
        assert!(rs[5].owners.follower && !rs[5].owners.leader);
        let plane = plane_of(&p, "x1", "y1");
        let view = [[0.0, 10.0], [0.0, 10.0]];
        // A1 = x1 in [0, 2] & y1 in [8, 10]: agent 1's box, exactly
        let a1 = project(&p, &plane, &rs[0].core, view);
        assert_eq!(a1.agent, 0);
        assert_eq!(
            a1.polygons,
            vec![vec![(2.0, 8.0), (2.0, 10.0), (0.0, 10.0), (0.0, 8.0)]]
        );
        // B1 is about agent 2, C1 about agent 3
        assert_eq!(project(&p, &plane, &rs[5].core, view).agent, 1);
        assert_eq!(project(&p, &plane, &rs[7].core, view).agent, 2);
        // D2 relates two agents: not drawn, with the reason
        let d2 = project(&p, &plane, &rs[3].core, view);
        assert!(d2.polygons.is_empty());
        assert_eq!(d2.not_drawn.as_deref(), Some("relates x1, y1, x2, y2"));
    }

    #[test]
    fn inline_regions_and_other_coordinates() {
        let text = r#"
name = "inline"
horizon = 3
[system]
state = ["x", "vx", "y"]
leader_inputs = ["u"]
A = [[1, 1, 0], [0, 1, 0], [0, 0, 1]]
B_leader = [[0], [1], [0]]
initial = [0, 0, 0]
[bounds]
state = { x = [-4, 4], vx = [-1, 1], y = [-4, 4] }
leader = { u = [-1, 1] }
[regions]
Obs = "x in [1, 2] & y in [-1, 1]"
Slow = "vx <= 0 & x >= 3"
[leader]
spec = "G[0,3] !Obs & F[1,3] (x + y >= 2 | x <= -3) & F[3,3] Slow & G[0,3] vx >= -1"
[follower]
spec = "true"
"#;
        let p = Problem::from_toml("inline.toml", text).unwrap();
        let rs = regions(&p);
        let names: Vec<&str> = rs.iter().map(|r| r.label.as_str()).collect();
        assert_eq!(names.len(), 4, "{names:?}");
        assert_eq!(names[0], "Obs");
        assert_eq!(names[2], "Slow");
        let plane = plane_of(&p, "x", "y");
        let view = [[-4.0, 4.0], [-4.0, 4.0]];
        // the negated obstacle is drawn as the obstacle
        let obs = project(&p, &plane, &rs[0].core, view);
        assert_eq!(obs.polygons.len(), 1);
        // a disjunction: two cells (a triangle and a band)
        let or = project(&p, &plane, &rs[1].core, view);
        assert_eq!(or.polygons.len(), 2);
        assert_eq!(or.polygons[0].len(), 3);
        // Slow: the vx constraint is ignored and listed
        let slow = project(&p, &plane, &rs[2].core, view);
        assert_eq!(slow.polygons.len(), 1);
        assert!(slow.ignored.contains("vx"));
        // vx >= -1 constrains no plane coordinate
        let v = project(&p, &plane, &rs[3].core, view);
        assert_eq!(v.not_drawn.as_deref(), Some("only constrains vx"));
    }

    #[test]
    fn position_names() {
        for n in ["x", "y", "x1", "y_2", "px", "pos_x", "r1_y"] {
            assert!(position_like(n), "{n}");
        }
        for n in ["vx", "v", "theta", "u"] {
            assert!(!position_like(n), "{n}");
        }
    }
}
