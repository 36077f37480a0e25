// The harness's outputs: report/index.html (static: the images side by side, heat maps with
// their colour bars, metric and cost tables; no scripts, no network), report/summary.json
// (every number) and a table on the terminal. Files appear complete or not at all.
#pragma once

#include <cstdio>
#include <string>

#include <nlohmann/json.hpp>

#include "harness/harness.h"

namespace asperity::harness {

nlohmann::json summary_json(const HarnessResult& result, const HarnessOptions& options);
void write_report(const HarnessResult& result, const HarnessOptions& options);
void print_summary(const HarnessResult& result, std::FILE* out);

// Text made safe inside HTML elements and attribute values.
std::string html_escape(const std::string& text);

}  // namespace asperity::harness
