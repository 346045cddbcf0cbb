//! `wheelwear scenario show|check`: print and validate scenario files.

use clap::Subcommand;
use wheelwear::scenario::{PAPER_TOML, Scenario};

#[derive(Subcommand)]
pub enum ScenarioCommand {
    /// Print a built-in scenario as a commented TOML file to copy and edit (or, with
    /// --full, any scenario with every default filled in).
    Show {
        /// Built-in name (`paper`) or a scenario file.
        #[arg(default_value = "paper")]
        name: String,
        /// Print the canonical form: every table and default value, no comments.
        #[arg(long)]
        full: bool,
    },
    /// Validate a scenario file; prints a summary, or one `error:` line and exits 1.
    Check {
        /// Scenario file (or a built-in name).
        file: String,
    },
}

pub fn run(what: ScenarioCommand) -> anyhow::Result<()> {
    match what {
        ScenarioCommand::Show { name, full } => {
            if !full && name == "paper" {
                print!("{PAPER_TOML}");
            } else {
                // A user's file (or --full): as the program reads it, defaults filled in.
                print!(
                    "{}",
                    Scenario::from_name_or_path(&name)?.to_full_toml_string()?
                );
            }
            Ok(())
        }
        ScenarioCommand::Check { file } => {
            let s = Scenario::from_name_or_path(&file)?;
            for w in s.warnings() {
                eprintln!("warning: {}: {w}", s.origin());
            }
            let g = s.network_graph();
            let m = s.operation_model();
            println!(
                "ok: {}: {} nodes, {} lines, {} states, {} section kinds × directions, grid {}×{}, {} seeds, hash {}",
                s.origin(),
                g.nodes().len(),
                g.lines().len(),
                m.states().len(),
                m.travel_kinds().len(),
                s.sweep.grid[0],
                s.sweep.grid[1],
                s.sweep.seeds,
                s.hash_hex()?
            );
            Ok(())
        }
    }
}
