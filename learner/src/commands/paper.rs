//! `skillmem-learner experiment paper`: every figure at the paper's
//! protocol, and an index that links them.
//!
//! Each figure runs as its command line would run it (the table below is
//! that command line's arguments), so `paper` runs exactly what the index
//! says to type.

use std::time::Instant;

use anyhow::Context;
use clap::Parser;

/// The figures `experiment paper` runs, in order (the name is also the file
/// stem), with their arguments; the defaults are the paper's protocol, and
/// `paper --quick` passes `--quick` on.
const PAPER: [(&str, &[&str]); 6] = [
    ("fig5", &["--plant", "arm2"]),
    ("fig6", &["--plant", "arm2"]),
    ("fig7", &["--plant", "arm2"]),
    ("fig8b", &["--plant", "affetto", "--shape", "50"]),
    ("fig8ck", &["--plant", "affetto"]),
    ("fig9", &["--plant", "affetto"]),
];

/// `experiment paper`: every figure into `out`, and an index.
pub fn run(out: &std::path::Path, quick: bool) -> anyhow::Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let start = Instant::now();
    let mut index = String::from("# The paper's figures, reproduced by skillmem\n\n");
    index.push_str(if quick {
        "Quick sizes (`--quick`): smoke runs, not the paper's protocol.\n\n"
    } else {
        "At the paper's protocol (10 repetitions of the bootstrapping figures, held-out seed 11).\n\n"
    });
    for (i, (name, given)) in PAPER.iter().enumerate() {
        let (dir, stem) = (out.join(name), name);
        let mut given = given.to_vec();
        if quick {
            given.push("--quick");
        }
        let mut args = vec!["skillmem-learner", "experiment", name];
        args.extend_from_slice(&given);
        let dir_text = dir.display().to_string();
        args.extend(["--out", dir_text.as_str()]);
        eprintln!(
            "paper: [{}/{}] {name} ({:.0} s so far)",
            i + 1,
            PAPER.len(),
            start.elapsed().as_secs_f64()
        );
        let cli =
            crate::Cli::try_parse_from(&args).with_context(|| format!("arguments of {name}"))?;
        cli.command
            .run()
            .with_context(|| format!("experiment {name}"))?;
        let summary = std::fs::read_to_string(dir.join(format!("{stem}.md"))).unwrap_or_default();
        let title = summary
            .lines()
            .next()
            .unwrap_or(name)
            .trim_start_matches("# ");
        index.push_str(&format!(
            "## {title}\n\n`skillmem-learner experiment {name} {}` — [numbers]({name}/{stem}.md), `{name}/{stem}.csv`, [SVG]({name}/{stem}.svg)\n\n",
            given.join(" ")
        ));
        if dir.join(format!("{stem}.png")).is_file() {
            index.push_str(&format!("![{title}]({name}/{stem}.png)\n\n"));
        }
    }
    index.push_str(&format!(
        "\nAll of it in {:.0} s.\n",
        start.elapsed().as_secs_f64()
    ));
    std::fs::write(out.join("index.md"), index).context("cannot write index.md")?;
    eprintln!("wrote {}", out.join("index.md").display());
    Ok(())
}
