#include "cli/run_flags.h"

namespace horde::cli {

void add_output_flags(CLI::App* cmd, RunFlags* f) {
  cmd->add_option("--out", f->out,
                  "write each step's predictions of the chosen demons here (CSV); the returns "
                  "go to OUT.returns.csv unless --returns is given");
  cmd->add_option("--out-every", f->out_every, "write only every Nth step's predictions to --out")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--rotate-mb", f->rotate_mb,
                  "start OUT.1.csv, OUT.2.csv, ... every M MB of --out");
  cmd->add_option("--returns", f->returns, "write each completed online return here (CSV)");
  cmd->add_option("--demons", f->demons, "the demons to write (default: those with output = true)")
      ->delimiter(',');
  cmd->add_option("--record", f->record,
                  "record the stream to this sensorimotor log (CSV, with a .json sidecar)");
  cmd->add_option("--report", f->report,
                  "write DIR/report.md with plots of the demons' errors (default: horde-run/)");
  cmd->add_option("--plot", f->plot, "with --report: the demons whose predictions are plotted")
      ->delimiter(',');
}

}  // namespace horde::cli
