// The harness's outputs: report/index.html (static: the images side by side, heat maps with
// their colour bars, metric and cost tables; no scripts, no network), report/summary.json
// (every number) and a table on the terminal. Files appear complete or not at all.
#pragma once

#include <cstdio>
#include <ostream>
#include <string>

#include <nlohmann/json.hpp>

#include "asperity/eval/bulge.h"
#include "asperity/render/blend_views.h"
#include "harness/harness.h"

namespace asperity::harness {

nlohmann::json summary_json(const HarnessResult& result, const HarnessOptions& options);
void write_report(const HarnessResult& result, const HarnessOptions& options);
void print_summary(const HarnessResult& result, std::FILE* out);

// Text made safe inside HTML elements and attribute values.
std::string html_escape(const std::string& text);

// Pieces the scene and sweep sections share (report.cpp).
std::string metric_text(const std::string& name, double value);  // with its unit
std::string view_path(const Job& job);  // its picture (PNG) inside the report folder
const Job* find_job(const HarnessResult& r, const SceneResult& s, Renderer renderer, Mode m);
const PairResult* find_pair(const SceneResult& s, Renderer a, Renderer b);

// A sweep's part of the report (sweep_report.cpp): the page section, with plots of every
// metric against the swept parameter for each renderer pair (drawn by gnuplot as SVG, from
// the numbers in sweeps/ID/metrics.tsv), an image strip per mode, and for an animation a
// WebM video per mode of the renderers' frames side by side (ffmpeg). Writes into
// sweeps/ID/ of the report folder; a missing gnuplot or ffmpeg is said on the page. The
// report shows it in index.html and alone in sweep-ID.html.
void write_sweep_section(std::ostream& html, const HarnessResult& r, const SweepResult& sweep,
                         const HarnessOptions& o);
nlohmann::json sweep_json(const HarnessResult& r, const SweepResult& sweep);

// What eval/bulge.h and render/blend_views.h measure of one blend, as JSON (blend_report.cpp;
// `asperity info --blends --json` and the report's blends.json).
nlohmann::json blend_json(const BlendSite& site, const BulgeMeasure& m);
nlohmann::json seam_json(const SeamMeasure& s);

// A scene's blends (blend_report.cpp): a table of what each blend of its surface adds
// (eval/bulge.h) with its seam's continuity on asperity's render, and that render with the
// added surface coloured (blends/<scene>-heat.png). Returns the numbers (an empty array for a
// surface without blends, which gets no section).
nlohmann::json write_blend_section(std::ostream& html, const HarnessResult& r, const SceneResult& s,
                                   const HarnessOptions& o);

}  // namespace asperity::harness
