#pragma once
// Output options that must not name one of the command's inputs (README,
// Reliability: "an output path that resolves to an input is refused").
//
// RefuseInputs(opt) adds a check to an output option: when its path names an
// existing file that is also the value of another option or positional of the
// same command (the same inode, so `./x.csv`, a hard link or a symlink count),
// the command stops with a usage error before anything is read or written.
// CLI11 checks an option's values after the whole command line is parsed, so
// the other options' values are all known by then. A folder given as an
// output (analyze's -o DIR) is not compared: it holds outputs beside inputs;
// nor is a device or FIFO (written in place), nor another output option.

#include <sys/stat.h>

#include <set>
#include <string>

#include <CLI/CLI.hpp>

#include "padface/core/io.h"

namespace padface::app {

// The options registered as outputs: not inputs of each other.
inline std::set<const CLI::Option*>& OutputOptions() {
  static std::set<const CLI::Option*> outputs;
  return outputs;
}

inline CLI::Option* RefuseInputs(CLI::Option* output, const CLI::App* command) {
  OutputOptions().insert(output);
  output->check(CLI::Validator(
      [output, command](std::string& path) -> std::string {
        // Only a regular file can be destroyed: devices, FIFOs and `-` are
        // written in place (WriteFileAtomic), a folder holds outputs.
        struct stat st;
        if (path.empty() || path == "-" || ::stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode))
          return {};
        for (const CLI::Option* other : command->get_options()) {
          if (other == output || OutputOptions().count(other)) continue;
          // The project's one check, worded as every command's; CLI11 puts
          // the option's name in front.
          if (Status clash = CheckOutputNotInput(path, "", other->results()); !clash)
            return clash.error().message.substr(1);
        }
        return {};
      },
      "", "output"));
  return output;
}

}  // namespace padface::app
