// Runs a program with an argument vector (never a shell string: nothing a user sent can become
// shell syntax) and collects its exit status and output. For the Slurm client commands.
#pragma once

#include <string>
#include <vector>

namespace dlcc::jobs {

struct CommandResult {
  int exit_code = -1;   // -1: could not start, or killed by a signal
  std::string out, err;
  bool ok() const { return exit_code == 0; }
};

// argv[0] is looked up on PATH. Waits for the program to end.
CommandResult RunCommand(const std::vector<std::string>& argv);

}  // namespace dlcc::jobs
