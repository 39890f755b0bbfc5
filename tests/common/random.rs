//! Random small problems for the differential and metamorphic tests: horizon ≤ 3, one or
//! two states, one leader and one follower input, small rational coefficients, random
//! F/G/U/∧/∨/¬ specs — built from a byte string (so proptest shrinks them toward the
//! simplest choices: choice 0 is always the simplest) and written as problem-file text, so
//! the loader and the formula parser are part of what is tested.

/// Reads choices from bytes; past the end every choice is 0.
pub struct Gen<'a> {
    bytes: &'a [u8],
    i: usize,
}

impl<'a> Gen<'a> {
    /// A generator over `bytes`.
    pub fn new(bytes: &'a [u8]) -> Gen<'a> {
        Gen { bytes, i: 0 }
    }
    /// A choice in `0..n`.
    pub fn next(&mut self, n: usize) -> usize {
        let b = self.bytes.get(self.i).copied().unwrap_or(0) as usize;
        self.i += 1;
        b % n.max(1)
    }
    /// One of `xs`.
    pub fn pick<T: Clone>(&mut self, xs: &[T]) -> T {
        xs[self.next(xs.len())].clone()
    }
}

/// A random problem's parts, kept apart so metamorphic tests can rewrite them.
#[derive(Debug, Clone)]
pub struct Spec {
    /// Horizon N.
    pub horizon: usize,
    /// State names.
    pub state: Vec<String>,
    /// `A` rows (rational text).
    pub a: Vec<Vec<String>>,
    /// `B_leader` rows.
    pub b_leader: Vec<Vec<String>>,
    /// `B_follower` rows.
    pub b_follower: Vec<Vec<String>>,
    /// `x[0]`.
    pub initial: Vec<String>,
    /// Leader input bounds.
    pub u: (String, String),
    /// Follower input bounds.
    pub w: (String, String),
    /// Leader spec text.
    pub leader: String,
    /// Follower spec text.
    pub follower: String,
}

impl Spec {
    /// The problem file.
    pub fn toml(&self) -> String {
        let row = |r: &[String]| {
            format!(
                "[{}]",
                r.iter()
                    .map(|x| format!("\"{x}\""))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        };
        let mat = |m: &[Vec<String>]| {
            format!(
                "[{}]",
                m.iter().map(|r| row(r)).collect::<Vec<_>>().join(", ")
            )
        };
        let names = self
            .state
            .iter()
            .map(|s| format!("\"{s}\""))
            .collect::<Vec<_>>()
            .join(", ");
        let bounds = self
            .state
            .iter()
            .map(|s| format!("{s} = [-4, 4]"))
            .collect::<Vec<_>>()
            .join(", ");
        format!(
            "name = \"random\"\nhorizon = {}\n[system]\nstate = [{names}]\nleader_inputs = [\"u\"]\n\
             follower_inputs = [\"w\"]\nA = {}\nB_leader = {}\nB_follower = {}\ninitial = {}\n\
             [bounds]\nstate = {{ {bounds} }}\nleader = {{ u = [\"{}\", \"{}\"] }}\n\
             follower = {{ w = [\"{}\", \"{}\"] }}\n[leader]\nspec = \"{}\"\n[follower]\nspec = \"{}\"\n",
            self.horizon,
            mat(&self.a),
            mat(&self.b_leader),
            mat(&self.b_follower),
            row(&self.initial),
            self.u.0,
            self.u.1,
            self.w.0,
            self.w.1,
            self.leader,
            self.follower
        )
    }
}

/// An atom over `vars`: `c·v (± c'·v') OP k`.
fn atom(g: &mut Gen, vars: &[String]) -> String {
    let coef = ["", "2*", "0.5*", "-"];
    let v = g.pick(vars);
    let mut s = format!("{}{v}", g.pick(&coef));
    if vars.len() > 1 && g.next(2) == 1 {
        let v2 = g.pick(vars);
        let sign = g.pick(&["+", "-"]);
        s = format!("{s} {sign} {}{v2}", g.pick(&["", "2*", "0.5*"]));
    }
    let op = g.pick(&[">=", "<=", ">", "<"]);
    let k = g.pick(&["0", "1", "-1", "1/2", "2", "-1/2", "3/2"]);
    format!("{s} {op} {k}")
}

/// A formula whose horizon is at most `budget`.
pub fn formula(g: &mut Gen, vars: &[String], budget: usize, depth: usize) -> String {
    let choices = if depth >= 3 { 1 } else { 8 };
    let interval = |g: &mut Gen| {
        let a = g.next(budget + 1);
        let b = a + g.next(budget - a + 1);
        (a, b)
    };
    match g.next(choices) {
        0 | 1 => atom(g, vars),
        2 => format!("!({})", formula(g, vars, budget, depth + 1)),
        3 => format!(
            "({} & {})",
            formula(g, vars, budget, depth + 1),
            formula(g, vars, budget, depth + 1)
        ),
        4 => format!(
            "({} | {})",
            formula(g, vars, budget, depth + 1),
            formula(g, vars, budget, depth + 1)
        ),
        5 => {
            let (a, b) = interval(g);
            format!("F[{a},{b}] ({})", formula(g, vars, budget - b, depth + 1))
        }
        6 => {
            let (a, b) = interval(g);
            format!("G[{a},{b}] ({})", formula(g, vars, budget - b, depth + 1))
        }
        _ => {
            let (a, b) = interval(g);
            format!(
                "(({}) U[{a},{b}] ({}))",
                formula(g, vars, budget - b, depth + 1),
                formula(g, vars, budget - b, depth + 1)
            )
        }
    }
}

/// A spec that looks ahead: usually a temporal operator starting at t ≥ 1 on top.
fn top(g: &mut Gen, vars: &[String], n: usize) -> String {
    match g.next(4) {
        0 => formula(g, vars, n, 0),
        k => {
            let a = 1 + g.next(n);
            let b = a + g.next(n - a + 1);
            let op = ["F", "G", "F"][k - 1];
            format!("{op}[{a},{b}] ({})", formula(g, vars, n - b, 1))
        }
    }
}

/// A random problem from `bytes`.
pub fn problem(bytes: &[u8]) -> Spec {
    let mut g = Gen::new(bytes);
    let horizon = 1 + g.next(3);
    let dims = 1 + g.next(2);
    let state: Vec<String> = ["x", "y"][..dims].iter().map(|s| s.to_string()).collect();
    let coef = ["1", "0", "1/2", "-1", "2"];
    let a: Vec<Vec<String>> = (0..dims)
        .map(|i| {
            (0..dims)
                .map(|j| {
                    if i == j {
                        g.pick(&["1", "1/2", "-1", "0"]).to_string()
                    } else {
                        g.pick(&["0", "0", "1/2", "1"]).to_string()
                    }
                })
                .collect()
        })
        .collect();
    let b_leader: Vec<Vec<String>> = (0..dims).map(|_| vec![g.pick(&coef).to_string()]).collect();
    let b_follower: Vec<Vec<String>> = (0..dims).map(|_| vec![g.pick(&coef).to_string()]).collect();
    let initial: Vec<String> = (0..dims)
        .map(|_| g.pick(&["0", "1", "-1", "1/2"]).to_string())
        .collect();
    let u = g.pick(&[("-1", "1"), ("0", "1"), ("-1/2", "1")]);
    let w = g.pick(&[("-1", "1"), ("0", "1"), ("0", "1/2")]);
    let leader = top(&mut g, &state, horizon);
    let follower = top(&mut g, &state, horizon);
    Spec {
        horizon,
        state,
        a,
        b_leader,
        b_follower,
        initial,
        u: (u.0.into(), u.1.into()),
        w: (w.0.into(), w.1.into()),
        leader,
        follower,
    }
}
