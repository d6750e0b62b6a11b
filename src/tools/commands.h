// The subcommands of the `ir_terrain` program. Each takes the arguments after its name and
// returns the process exit code; usage errors throw tools::UsageError.
#pragma once

#include <string>
#include <vector>

namespace ir_terrain::tools {

using Arguments = std::vector<std::string>;

int runSimulate(const Arguments& args);

}  // namespace ir_terrain::tools
