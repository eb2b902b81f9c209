// padface: reads emotion from faces and puts emotion on an avatar's face.
// A thin main: parses flags and hands over to the subcommands.
//
// Compiled into two binaries (apps/padface/CMakeLists.txt):
//   padface-full  every subcommand, in process (links OpenCV, dlib, GL, V4L2,
//                 Ceres: ~140 shared libraries, ~0.5 s before main runs).
//   padface       the front users run (PADFACE_FRONT): links only the core and
//                 the forward model. The light subcommands (emotion,
//                 questionnaire, forward), --help, --version and errors in the
//                 command name run here in a few milliseconds; every other
//                 subcommand is exec'd as padface-full from the same
//                 directory with the same arguments. Its list of heavy
//                 subcommands and their summaries is generated at build time
//                 from `padface-full --list-commands`, so the two cannot
//                 disagree.
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#include "commands.h"
#include "number_options.h"
#include "padface/core/io.h"

namespace {

using namespace padface::app;

constexpr const char* kSummary =
    "padface " PADFACE_VERSION
    ": emotion (PAD) from faces and faces from emotion, after Zhang et al., ACII 2007";

#ifdef PADFACE_FRONT
struct HeavyCommand {
  const char* name;
  const char* summary;
};
constexpr HeavyCommand kHeavyCommands[] = {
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

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{kSummary};
  app.require_subcommand(1);
  app.set_version_flag("--version", "padface " PADFACE_VERSION);
  int rc = kExitOk;
  AddEmotionCommand(app, &rc);
  AddQuestionnaireCommand(app, &rc);
  AddForwardCommand(app, &rc);
#ifdef PADFACE_FRONT
  for (const HeavyCommand& c : kHeavyCommands) {
    // Everything after the name (its --help too) is padface-full's to parse.
    CLI::App* sub = app.add_subcommand(c.name, c.summary);
    sub->set_help_flag();
    sub->prefix_command();
    sub->callback([argv] { std::exit(ExecFull(argv)); });
  }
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
  if (argc == 3 && std::string(argv[1]) == "--list-commands") {
    // For the front's build: the subcommands it hands over, one C++
    // initialiser per line, written to argv[2] (the front's own ones are
    // left out).
    std::ofstream out(argv[2]);
    for (const CLI::App* sub : app.get_subcommands({})) {
      const std::string name = sub->get_name();
      if (name == "emotion" || name == "questionnaire" || name == "forward") continue;
      out << "{\"" << name << "\", \"";
      for (const char ch : sub->get_description()) {
        if (ch == '"' || ch == '\\') out << '\\';
        out << (ch == '\n' ? ' ' : ch);
      }
      out << "\"},\n";
    }
    out.close();
    if (!out) {
      std::cerr << "padface-full: cannot write " << argv[2] << "\n";
      return kExitFailure;
    }
    return kExitOk;
  }
#endif
  RequireFiniteFloats(&app);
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
