// padface: reads emotion from faces and puts emotion on an avatar's face.
// A thin main: parses flags and hands over to the subcommands.
#include <cstdio>
#include <iostream>

#include <CLI/CLI.hpp>

#include "commands.h"

int main(int argc, char** argv) {
  using namespace padface::app;
  CLI::App app{"padface " PADFACE_VERSION
               ": emotion (PAD) from faces and faces from emotion, after Zhang et al., "
               "ACII 2007"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "padface " PADFACE_VERSION);
  int rc = kExitOk;
  AddEmotionCommand(app, &rc);
  AddQuestionnaireCommand(app, &rc);
  AddForwardCommand(app, &rc);
  AddFitCommand(app, &rc);
  AddAnalyzeCommand(app, &rc);
  AddTrainCommand(app, &rc);
  AddDbCommand(app, &rc);
  AddCamerasCommand(app, &rc);
  AddTrackCommand(app, &rc);
  AddEstimateCommand(app, &rc);
  AddRenderCommand(app, &rc);
  AddLiveCommand(app, &rc);
  AddRecordCommand(app, &rc);
  AddReplayCommand(app, &rc);
  AddNeutralCommand(app, &rc);
  AddCalibrateCommand(app, &rc);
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
  std::fflush(stdout);
  return rc;
}
