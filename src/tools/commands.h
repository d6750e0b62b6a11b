// The subcommands of the `ir_terrain` program. Each takes the arguments after its name and
// returns the process exit code; usage errors throw tools::UsageError.
#pragma once

#include <string>
#include <vector>

namespace ir_terrain::tools {

using Arguments = std::vector<std::string>;

int runSimulate(const Arguments& args);
int runTrain(const Arguments& args);
int runAnalyze(const Arguments& args);
int runFeatures(const Arguments& args);
int runCompare(const Arguments& args);
int runEvaluate(const Arguments& args);
int runExport(const Arguments& args);
int runLabels(const Arguments& args);

}  // namespace ir_terrain::tools
