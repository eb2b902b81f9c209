#pragma once
// The padface subcommands. Each Add*Command registers one subcommand on the
// CLI11 app; when it runs it stores its exit code in *rc:
//   0 success, 1 failure (bad input file, no result), 2 bad usage.

#include <CLI/CLI.hpp>

namespace padface::app {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitUsage = 2;

void AddEmotionCommand(CLI::App& app, int* rc);
void AddQuestionnaireCommand(CLI::App& app, int* rc);
void AddForwardCommand(CLI::App& app, int* rc);
void AddFitCommand(CLI::App& app, int* rc);
void AddAnalyzeCommand(CLI::App& app, int* rc);
void AddTrainCommand(CLI::App& app, int* rc);
void AddDbCommand(CLI::App& app, int* rc);
void AddDbBuildCommand(CLI::App* db, int* rc);     // cmd_db_build.cc
void AddDbEvaluateCommand(CLI::App* db, int* rc);  // cmd_db_evaluate.cc
void AddCamerasCommand(CLI::App& app, int* rc);
void AddExportAvatarCommand(CLI::App& app, int* rc);
void AddTrackCommand(CLI::App& app, int* rc);
void AddEstimateCommand(CLI::App& app, int* rc);
void AddRenderCommand(CLI::App& app, int* rc);
void AddLiveCommand(CLI::App& app, int* rc);
void AddRecordCommand(CLI::App& app, int* rc);
void AddReplayCommand(CLI::App& app, int* rc);
void AddNeutralCommand(CLI::App& app, int* rc);
void AddCalibrateCommand(CLI::App& app, int* rc);

}  // namespace padface::app
