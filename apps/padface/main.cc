// padface: reads emotion from faces and puts emotion on an avatar's face.
// A thin main: parses flags and hands over to the subcommands.
//
// Compiled into two binaries (apps/padface/CMakeLists.txt):
//   padface-full  every subcommand, in process (links OpenCV, dlib, GL, V4L2,
//                 Ceres: ~140 shared libraries, ~0.5 s before main runs).
//   padface       the front users run (PADFACE_FRONT): links only the core and
//                 the forward model. The light subcommands (emotion,
//                 questionnaire, forward), --help, --version and errors in the
//                 command name run here in a few milliseconds. The heavy
//                 subcommands' command lines are compiled in as data
//                 (command_spec.h, generated at build time from
//                 `padface-full --list-commands`, so the two cannot
//                 disagree): the front parses them itself, answers their
//                 --help and structural errors (unknown option, missing value
//                 or required option, excluded pairs), and execs a command
//                 line that parses as padface-full from the same directory
//                 with the same arguments, which converts and checks the
//                 values and runs it.
#include <malloc.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#include "command_spec.h"
#include "commands.h"
#include "number_options.h"
#include "padface/core/io.h"

namespace {

using namespace padface::app;

constexpr const char* kSummary =
    "padface " PADFACE_VERSION
    ": emotion (PAD) from faces and faces from emotion, after Zhang et al., ACII 2007";

#ifdef PADFACE_FRONT
constexpr SpecCommand kHeavyCommands[] = {
#define PADFACE_SPEC_COMMANDS
#include "heavy_commands.inc"
#undef PADFACE_SPEC_COMMANDS
};
constexpr SpecOption kHeavyOptions[] = {
#include "heavy_commands.inc"
};

// Replaces this process by padface-full (next to this binary) with argv.
int ExecFull(char** argv) {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  const std::string full = ((ec ? std::filesystem::path(argv[0]) : self).parent_path() /
                            "padface-full")
                               .string();
  std::fflush(stdout);
  ::execv(full.c_str(), argv);
  std::cerr << "padface: cannot run " << full << ": " << std::strerror(errno)
            << " (padface-full must be installed next to padface)\n";
  return kExitFailure;
}
#endif

#ifndef PADFACE_FRONT
// glibc's malloc, left to its defaults, hands every block over 128 KB (a
// 136 x 136 matrix of the neutral's posterior, a decoded frame, the
// detector's image pyramid) to a fresh mmap and returns freed memory at the
// top of each thread's heap to the kernel, so the next frame's blocks are
// mapped and zeroed anew: ~17,000 page faults for six CREMA-D clips, of
// which ~2,700 are the process's start. Kept instead (blocks under 32 MB
// from the heap, nothing trimmed until 128 MB lie free at its top), a batch
// takes ~7,700 and ~7% less CPU (-4% at -j 1); the peak resident memory is the same (it is
// the peak the work needs), and no result depends on where a block lives.
void KeepFreedMemoryForTheNextFrames() {
  ::mallopt(M_MMAP_THRESHOLD, 32 << 20);
  ::mallopt(M_TRIM_THRESHOLD, 128 << 20);
}
#endif

}  // namespace

int main(int argc, char** argv) {
#ifndef PADFACE_FRONT
  KeepFreedMemoryForTheNextFrames();
#endif
  CLI::App app{kSummary};
  app.require_subcommand(1);
  app.set_version_flag("--version", "padface " PADFACE_VERSION);
  int rc = kExitOk;
  AddEmotionCommand(app, &rc);
  AddQuestionnaireCommand(app, &rc);
  AddForwardCommand(app, &rc);
#ifdef PADFACE_FRONT
  // Light commands' floats are checked as padface-full checks them; the
  // heavy ones' values are padface-full's to convert and check.
  RequireFiniteFloats(&app);
  AddSpecCommands(app, kHeavyCommands, kHeavyOptions, [argv] { std::exit(ExecFull(argv)); });
#else
  AddFitCommand(app, &rc);
  AddAnalyzeCommand(app, &rc);
  AddTrainCommand(app, &rc);
  AddDbCommand(app, &rc);
  AddCamerasCommand(app, &rc);
  AddExportAvatarCommand(app, &rc);
  AddTrackCommand(app, &rc);
  AddEstimateCommand(app, &rc);
  AddRenderCommand(app, &rc);
  AddLiveCommand(app, &rc);
  AddRecordCommand(app, &rc);
  AddReplayCommand(app, &rc);
  AddNeutralCommand(app, &rc);
  AddCalibrateCommand(app, &rc);
  RequireFiniteFloats(&app);
  if (argc == 3 && std::string(argv[1]) == "--list-commands") {
    // For the front's build: the command lines of the subcommands it hands
    // over (command_spec.h), written to argv[2].
    std::ofstream out(argv[2]);
    WriteCommandSpec(app, {"emotion", "questionnaire", "forward"}, out);
    out.close();
    if (!out) {
      std::cerr << "padface-full: cannot write " << argv[2] << "\n";
      return kExitFailure;
    }
    return kExitOk;
  }
#endif
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::cout << app.help();
    return kExitOk;
  } catch (const CLI::CallForAllHelp&) {
    std::cout << app.help("", CLI::AppFormatMode::All);
    return kExitOk;
  } catch (const CLI::CallForVersion&) {
    std::cout << "padface " PADFACE_VERSION << "\n";
    return kExitOk;
  } catch (const CLI::ParseError& e) {
    // Help of the subcommand that failed, if any.
    std::cerr << "padface: " << e.what() << "\n";
    for (const CLI::App* sub : app.get_subcommands()) {
      std::cerr << "run 'padface " << sub->get_name() << " --help' for usage\n";
      return kExitUsage;
    }
    std::cerr << "run 'padface --help' for usage\n";
    return kExitUsage;
  }
  // A full disk or a closed pipe on stdout is a failure, not a silent loss.
  if (padface::Status st = padface::FlushStdout(); !st) {
    std::cerr << "padface: " << st.error().message << "\n";
    return rc == kExitOk ? kExitFailure : rc;
  }
  return rc;
}
