// dlcc: the command line tool. `dlcc solve JOB.json` runs a job on this machine; the other
// commands (clients/cli/remote.h) talk to a dlccd.
#include <exception>
#include <functional>
#include <iostream>

#include <CLI/CLI.hpp>

#include "clients/cli/remote.h"
#include "clients/cli/solve_command.h"
#include "engine/util/allocator.h"
#include "jobs/executor/worker.h"

int main(int argc, char** argv) {
  dlcc::engine::RetainFreedMemory();  // before any thread starts (dlcc solve runs the engine)
  CLI::App app{"dlcc: dynamic load carrying capacity of robots.\n"
               "Exit codes: 0 done; 1 internal error or server unreachable; 2 invalid input;\n"
               "3 not found; 4 conflict or not finished; 5 not allowed (401, 403);\n"
               "6 the job or sweep ended failed or cancelled; 7 the server is busy (429, 503)."};
  app.require_subcommand(1);
  dlcc::cli::RemoteOptions remote;
  std::function<int()> remote_command;
  dlcc::cli::AddRemoteCommands(app, remote, &remote_command);

  dlcc::cli::SolveOptions solve;
  bool no_series = false;
  CLI::App* solve_command = app.add_subcommand(
      "solve", "Solve a job locally and print the result JSON (exit 0 ok, 2 invalid job, 1 error)");
  solve_command->add_option("job", solve.job_path, "job description (JSON file, - for stdin)")
      ->required();
  solve_command->add_option("--out", solve.out_dir,
                            "also write result.json and the CSVs (given path, optimal and refined trajectories, history) into this folder");
  solve_command->add_flag("--no-series", no_series, "leave the time series out of stdout");

  std::string worker_spec, worker_out;
  int worker_start = -1;
  CLI::App* worker_command = app.add_subcommand(
      "worker", "Solve one start of a job's optimal study from a worker spec (run by dlccd's "
                "Slurm executor on a compute node; exit 0 written, 2 bad spec or start, 1 error)");
  worker_command->add_option("--spec", worker_spec, "the job's spec.json")->required();
  worker_command->add_option("--start", worker_start, "the start's index, from 0")->required();
  worker_command->add_option("--out", worker_out, "where its outcome goes (written atomically)")
      ->required();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    if (*solve_command) {
      solve.with_series = !no_series;
      return dlcc::cli::RunSolve(solve);
    }
    if (*worker_command) return dlcc::jobs::RunWorkerStart(worker_spec, worker_start, worker_out, std::cerr);
    if (remote_command) return remote_command();
  } catch (const std::exception& e) {
    std::cerr << "dlcc: internal error: " << e.what() << "\n";
    return 1;
  }
  return 1;
}
