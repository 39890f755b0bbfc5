//! `stackstl plot` and `synth --svg`: the SVG parses, has one group (one `<polyline>`) per
//! trajectory and one group (one `<polygon>`) per region cell, renders to a non-blank PNG,
//! and bad input is exit 2 with a clear message.

mod common;

use common::{code, run, stderr, tmp, write};

/// A parsed SVG document's text (roxmltree borrows it).
fn parse(text: &str) -> roxmltree::Document<'_> {
    roxmltree::Document::parse(text).expect("the plot is well-formed SVG/XML")
}

fn has_class(n: &roxmltree::Node, class: &str) -> bool {
    n.attribute("class")
        .is_some_and(|c| c.split_whitespace().any(|w| w == class))
}

/// The `<g>` groups of a class.
fn groups<'a, 'i>(doc: &'a roxmltree::Document<'i>, class: &str) -> Vec<roxmltree::Node<'a, 'i>> {
    doc.descendants()
        .filter(|n| n.has_tag_name("g") && has_class(n, class))
        .collect()
}

fn count_tag(n: &roxmltree::Node, tag: &str) -> usize {
    n.descendants().filter(|d| d.has_tag_name(tag)).count()
}

/// Runs `plot` and returns the SVG text.
fn plot(args: &[&str], dir: &std::path::Path, name: &str) -> String {
    let out = dir.join(name).display().to_string();
    let mut all = vec!["plot"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["-o", &out]);
    let o = run(&all);
    assert_eq!(code(&o), 0, "plot failed: {}", stderr(&o));
    std::fs::read_to_string(&out).expect("the SVG was written")
}

/// A `check` certificate of chase_2d with plan uL = (1, 1), then edited so that every
/// kind of play is present and distinct: witness (1, 1), fallback (0, 0), worst-case
/// response (1/2, 1/2), and counterexamples (0, 1) at iteration 1 and (1, 0) at iteration 2.
/// (`plot` draws a certificate; it does not re-check it — `verify` does.)
fn chase_certificate(dir: &std::path::Path) -> String {
    let plan = write(dir, "plan.json", r#"{"leader": [[1], [1]]}"#);
    let cert = dir.join("chase.json").display().to_string();
    let o = run(&["check", "problems/small/chase_2d.toml", &plan, "-o", &cert]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let mut c = common::json(&cert);
    c["follower_witness"] = serde_json::json!([["1"], ["1"]]);
    c["worst_case"]["response"] = serde_json::json!([["1/2"], ["1/2"]]);
    c["counterexamples"] = serde_json::json!([
        {"iteration": 1, "follower": [["0"], ["1"]], "broke": "leader-spec"},
        {"iteration": 2, "follower": [["1"], ["0"]], "broke": "cost-bound"}
    ]);
    std::fs::write(&cert, serde_json::to_string_pretty(&c).unwrap()).unwrap();
    cert
}

#[test]
fn one_path_per_trajectory_and_one_shape_per_region() {
    let d = tmp();
    let cert = chase_certificate(d.path());
    let svg = plot(&[&cert], d.path(), "chase.svg");
    assert!(!svg.contains("stackstl-mark"), "every marker is rewritten");
    let doc = parse(&svg);
    assert_eq!(doc.root_element().tag_name().name(), "svg");

    let trajs = groups(&doc, "trajectory");
    let classes: Vec<&str> = trajs
        .iter()
        .map(|g| g.attribute("class").unwrap())
        .collect();
    // drawn least important first: counterexamples, worst case, fallback, witness
    assert_eq!(
        classes,
        [
            "trajectory counterexample",
            "trajectory counterexample",
            "trajectory worst-case",
            "trajectory fallback",
            "trajectory witness"
        ]
    );
    for g in &trajs {
        assert_eq!(count_tag(g, "polyline"), 1, "one path per trajectory");
    }
    let iters: Vec<&str> = trajs
        .iter()
        .filter_map(|g| g.attribute("data-iteration"))
        .collect();
    assert_eq!(iters, ["2", "1"]);
    // the witness polyline has one vertex per time step 0..=2
    let witness = trajs.last().unwrap();
    let pts = witness
        .descendants()
        .find(|n| n.has_tag_name("polyline"))
        .unwrap()
        .attribute("points")
        .unwrap();
    assert_eq!(pts.split_whitespace().count(), 3);

    // chase_2d's specs mention two regions: x >= 1 & y >= 1 (leader), y >= x (follower)
    let regions = groups(&doc, "region");
    assert_eq!(regions.len(), 2);
    for g in &regions {
        assert_eq!(count_tag(g, "polygon"), 1, "one shape per region");
    }
    assert!(has_class(&regions[0], "leader") && has_class(&regions[1], "follower"));
    // the leader's box [1, 5]^2 (clipped by the state bounds) and the follower's
    // half-plane y >= x clipped to [-5, 5]^2, a triangle
    let corners = |g: &roxmltree::Node| {
        g.descendants()
            .find(|n| n.has_tag_name("polygon"))
            .unwrap()
            .attribute("points")
            .unwrap()
            .split_whitespace()
            .count()
    };
    assert_eq!(corners(&regions[0]), 4);
    assert_eq!(corners(&regions[1]), 3);
    assert_eq!(groups(&doc, "start").len(), 1);
    // labels and axis names are text
    let texts: Vec<String> = doc
        .descendants()
        .filter(|n| n.has_tag_name("text"))
        .filter_map(|n| n.text().map(|t| t.trim().to_string()))
        .collect();
    for want in ["x", "y", "t=1", "t=2", "1", "2", "chase-2d: cooperative"] {
        assert!(
            texts.iter().any(|t| t == want),
            "no text `{want}` in {texts:?}"
        );
    }
}

#[test]
fn paper_case_regions_and_agents() {
    let d = tmp();
    // Case 1: the five named regions, one box each
    let cert = d.path().join("di.json").display().to_string();
    let o = run(&[
        "check",
        "problems/paper/double_integrator.toml",
        "problems/paper/plans/antagonistic.json",
        "-o",
        &cert,
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let svg = plot(&[&cert], d.path(), "di.svg");
    let doc = parse(&svg);
    let names: Vec<&str> = groups(&doc, "region")
        .iter()
        .map(|g| g.attribute("data-region").unwrap())
        .collect();
    assert_eq!(names, ["A1", "A2", "A3", "B1", "B2"]);
    let trajs = groups(&doc, "trajectory");
    assert_eq!(trajs.len(), 1, "antagonistic: the fallback play only");
    assert!(has_class(&trajs[0], "fallback"));

    // Projected on the velocities, no region is drawable, and each says why
    let svg = plot(&[&cert, "--axes", "vx,vy"], d.path(), "v.svg");
    let doc = parse(&svg);
    assert!(groups(&doc, "region").is_empty());
    assert!(svg.contains("A1 not drawn: only constrains x, y."), "{svg}");

    // Multi-agent: one trajectory per agent, the leader's robot in the leader's colour,
    // the follower's two robots in the follower's colours; D2, D3 relate agents.
    let cert = d.path().join("ma.json").display().to_string();
    let o = run(&[
        "check",
        "problems/paper/multi_agent.toml",
        "problems/paper/plans/multi_agent_cooperative.json",
        "-o",
        &cert,
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let svg = plot(&[&cert], d.path(), "ma.svg");
    let doc = parse(&svg);
    let witness: Vec<_> = groups(&doc, "trajectory")
        .into_iter()
        .filter(|g| has_class(g, "witness"))
        .collect();
    let agents: Vec<&str> = witness
        .iter()
        .map(|g| g.attribute("data-agent").unwrap())
        .collect();
    let mut sorted = agents.clone();
    sorted.sort();
    assert_eq!(sorted, ["1", "2", "3"]);
    let stroke = |agent: &str| {
        let g = witness
            .iter()
            .find(|g| g.attribute("data-agent") == Some(agent))
            .unwrap();
        g.descendants()
            .find(|n| n.has_tag_name("polyline"))
            .unwrap()
            .attribute("stroke")
            .unwrap()
            .to_ascii_lowercase()
    };
    assert_eq!(stroke("1"), "#1f5fa8", "the leader's robot is blue");
    assert_ne!(stroke("2"), stroke("1"));
    assert_ne!(stroke("3"), stroke("1"));
    assert_eq!(groups(&doc, "start").len(), 3);
    let regions: Vec<&str> = groups(&doc, "region")
        .iter()
        .map(|g| g.attribute("data-region").unwrap())
        .collect();
    assert_eq!(regions, ["A1", "A2", "A3", "B1", "B2", "C1"]);
    assert!(svg.contains("D2 not drawn: relates x1, y1, x2, y2."));
    assert!(
        svg.contains("x1, x2, x3"),
        "the axis names every agent's coordinate"
    );
}

#[test]
fn refuted_and_no_plan_certificates() {
    let d = tmp();
    let cert = d.path().join("r.json").display().to_string();
    let o = run(&[
        "check",
        "problems/paper/double_integrator.toml",
        "problems/paper/plans/refuted.json",
        "-o",
        &cert,
    ]);
    assert_eq!(code(&o), 1, "{}", stderr(&o));
    let svg = plot(&[&cert], d.path(), "r.svg");
    let doc = parse(&svg);
    let classes: Vec<&str> = groups(&doc, "trajectory")
        .iter()
        .map(|g| g.attribute("class").unwrap())
        .collect();
    // check's diagnosis gives a refuted plan its worst case over the best responses too
    assert_eq!(
        classes,
        [
            "trajectory worst-case",
            "trajectory fallback",
            "trajectory refuting"
        ]
    );

    // no plan: the regions and the start, no trajectory
    let cert = d.path().join("n.json").display().to_string();
    let o = run(&[
        "synth",
        "problems/small/chase_2d.toml",
        "--follower",
        "adversarial",
        "-q",
        "-o",
        &cert,
    ]);
    assert_eq!(code(&o), 1, "{}", stderr(&o));
    for args in [vec![cert.as_str()], vec![cert.as_str(), "--timeline"]] {
        let svg = plot(&args, d.path(), "n.svg");
        let doc = parse(&svg);
        assert!(groups(&doc, "trajectory").is_empty());
        assert!(svg.contains("no leader plan in this certificate"));
    }
}

#[test]
fn timeline_has_one_signal_per_conjunct() {
    let d = tmp();
    let cert = d.path().join("di.json").display().to_string();
    let o = run(&[
        "check",
        "problems/paper/double_integrator.toml",
        "problems/paper/plans/cooperative.json",
        "-o",
        &cert,
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let svg = plot(&[&cert, "--timeline"], d.path(), "t.svg");
    let doc = parse(&svg);
    let sigs: Vec<&str> = groups(&doc, "signal")
        .iter()
        .map(|g| g.attribute("data-formula").unwrap())
        .collect();
    assert_eq!(
        sigs,
        [
            "F[1,10] A1",
            "G[14,16] A2",
            "F[20,25] A3",
            "F[4,9] B1",
            "G[12,13] B2"
        ]
    );
    // each windowed conjunct: the whole signal (N + 1 points) and its window part
    for g in groups(&doc, "signal") {
        let lines: Vec<usize> = g
            .descendants()
            .filter(|n| n.has_tag_name("polyline"))
            .map(|n| n.attribute("points").unwrap().split_whitespace().count())
            .collect();
        assert_eq!(lines[0], 26);
        assert_eq!(lines.len(), 2);
    }
    assert_eq!(groups(&doc, "window").len(), 5);
    assert!(svg.contains("leader spec φL: ρ"));
}

#[test]
fn synth_svg_writes_the_plot_and_it_renders_to_png() {
    let d = tmp();
    let svg_path = d.path().join("s.svg");
    let o = run(&[
        "synth",
        "problems/small/chase_2d.toml",
        "-q",
        "--svg",
        svg_path.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let svg = std::fs::read_to_string(&svg_path).unwrap();
    let doc = parse(&svg);
    assert!(!groups(&doc, "trajectory").is_empty());

    // Render with resvg: the picture is not blank (many non-white pixels, several colours).
    let mut opt = resvg::usvg::Options::default();
    opt.fontdb_mut().load_system_fonts();
    let tree = resvg::usvg::Tree::from_str(&svg, &opt).expect("usvg reads the plot");
    let size = tree.size().to_int_size();
    assert_eq!((size.width(), size.height()), (1160, 800));
    let mut pixmap = resvg::tiny_skia::Pixmap::new(size.width(), size.height()).unwrap();
    pixmap.fill(resvg::tiny_skia::Color::WHITE);
    resvg::render(
        &tree,
        resvg::tiny_skia::Transform::default(),
        &mut pixmap.as_mut(),
    );
    let px = pixmap.pixels();
    let inked = px
        .iter()
        .filter(|p| (p.red(), p.green(), p.blue()) != (255, 255, 255))
        .count();
    assert!(
        inked * 50 > px.len(),
        "only {inked} of {} pixels are drawn",
        px.len()
    );
    let colours: std::collections::BTreeSet<(u8, u8, u8)> = px
        .iter()
        .map(|p| (p.red() / 32, p.green() / 32, p.blue() / 32))
        .collect();
    assert!(colours.len() >= 4, "{colours:?}");
    let png = pixmap.encode_png().unwrap();
    assert!(png.len() > 1000 && png.starts_with(b"\x89PNG"));
}

#[test]
fn one_dimensional_problems_plot_against_time() {
    let d = tmp();
    let cert = d.path().join("c.json").display().to_string();
    let o = run(&[
        "synth",
        "problems/small/cooperative_1d.toml",
        "-q",
        "-o",
        &cert,
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let svg = plot(&[&cert], d.path(), "c.svg");
    let doc = parse(&svg);
    // x >= 1 (leader) and x >= 2 (follower): bands over the whole time axis
    assert_eq!(groups(&doc, "region").len(), 2);
    assert!(svg.contains(">\nt\n</text>"), "the horizontal axis is time");
}

#[test]
fn bad_input_is_exit_2() {
    let d = tmp();
    let cert = chase_certificate(d.path());
    let out = d.path().join("o.svg").display().to_string();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["plot", "/nonexistent/cert.json", "-o", &out],
            "cannot read",
        ),
        (
            vec!["plot", &cert, "-o", &out, "--axes", "x,q"],
            "unknown axis `q`",
        ),
        (
            vec!["plot", &cert, "-o", &out, "--axes", "x,x"],
            "the two axes must differ",
        ),
        (
            vec!["plot", &cert, "-o", &out, "--axes", "x"],
            "two names separated by a comma",
        ),
        (
            vec!["plot", &cert, "-o", &out, "--problem", "/nonexistent.toml"],
            "cannot read the problem file",
        ),
        (
            vec![
                "plot",
                &cert,
                "-o",
                &out,
                "--problem",
                "problems/paper/double_integrator.toml",
            ],
            "does not fit the problem",
        ),
        (vec!["plot", &cert], "--output"),
    ];
    for (args, want) in cases {
        let o = run(&args);
        assert_eq!(code(&o), 2, "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(want), "{args:?}: {}", stderr(&o));
    }
    let not_json = write(d.path(), "bad.json", "{ not json");
    let o = run(&["plot", &not_json, "-o", &out]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("is not a stackstl certificate"));
    assert!(
        !std::path::Path::new(&out).exists(),
        "nothing written on bad input"
    );
}
