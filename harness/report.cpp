#include "harness/report.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>

#include "asperity/image/compare.h"
#include "asperity/util/files.h"

namespace asperity::harness {

namespace fs = std::filesystem;

std::string html_escape(const std::string& t) {
  std::string out;
  for (char c : t) switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  return out;
}

namespace {

std::string fmt(const char* f, double v) {
  if (!std::isfinite(v)) return v > 0 ? "inf" : "–";
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

double linear_to_srgb(double v) {
  v = std::clamp(v, 0.0, 1.0);
  return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1 / 2.4) - 0.055;
}

// The picture of a job for the page: shaded colour in sRGB, normals as n·½ + ½, depth as
// grey from near (light) to far (dark) over the range the scene's images share.
void write_view(const Job& j, const std::string& path, double near, double far) {
  const Image c = read_image(j.image);
  Image v(c.width, c.height, {"R", "G", "B", "A"});
  for (int y = 0; y < c.height; ++y)
    for (int x = 0; x < c.width; ++x) {
      const float* p = c.at(x, y);
      float* q = v.at(x, y);
      q[3] = p[3];
      for (int k = 0; k < 3; ++k) {
        double val = p[k];
        if (j.mode == Mode::Shaded) val = linear_to_srgb(val);
        // The medium's light is premultiplied by its alpha; a PNG's colour is not.
        if (j.mode == Mode::Volume) val = p[3] > 0 ? linear_to_srgb(std::min(1.0, val / p[3])) : 0;
        if (j.mode == Mode::Depth)
          val = far > near ? 0.9 - 0.75 * (val - near) / (far - near) : 0.5;
        q[k] = float(val);
      }
    }
  write_image(v, path);
}

std::string colour_bar(Mode m) {
  std::string stops;
  for (const HeatStop& s : kHeatScale) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "%srgb(%d,%d,%d) %d%%", stops.empty() ? "" : ", ",
                  int(s.r * 255 + 0.5), int(s.g * 255 + 0.5), int(s.b * 255 + 0.5),
                  int(s.at * 100 + 0.5));
    stops += buf;
  }
  const char* top = m == Mode::Shaded || m == Mode::Volume ? "0.1 |ΔRGB|"
                    : m == Mode::Normal                    ? "5°"
                                                           : "1 % of t";
  return "<div class=\"bar\"><span>0</span><i style=\"background: linear-gradient(to right, " +
         stops + ")\"></i><span>" + top +
         "</span></div><div class=\"key\"><b class=\"ma\"></b>first only <b "
         "class=\"gr\"></b>second only</div>";
}

const char* kStyle = R"(
body { font: 14px/1.4 system-ui, sans-serif; margin: 24px; color: #222; background: #fafafa; }
h1 { font-size: 22px; margin: 0 0 4px; } h2 { font-size: 18px; margin: 32px 0 4px; border-top: 1px solid #ccc; padding-top: 16px; }
table { border-collapse: collapse; margin: 8px 0; } td, th { padding: 2px 8px; border-bottom: 1px solid #e4e4e4; text-align: right; }
th { background: #eee; } td:first-child, th:first-child { text-align: left; }
.pass { color: #176b1c; font-weight: 600; } .fail { color: #b3141b; font-weight: 600; } .dim { color: #888; }
.grid { display: grid; grid-template-columns: 70px repeat(5, auto); gap: 6px; align-items: center; justify-items: start; }
.grid img { image-rendering: pixelated; width: 192px; height: auto; background: repeating-conic-gradient(#ccc 0 25%, #eee 0 50%) 0 0 / 16px 16px; }
.grid .h { font-weight: 600; }
.bar { display: flex; align-items: center; gap: 4px; font-size: 11px; } .bar i { display: inline-block; width: 120px; height: 10px; }
.key { font-size: 11px; } .key b { display: inline-block; width: 10px; height: 10px; margin: 0 2px 0 6px; }
.ma { background: #f0f; } .gr { background: #0f0; }
.plots { display: flex; flex-wrap: wrap; gap: 8px; } .plots img { width: 400px; height: auto; }
.strip img { image-rendering: pixelated; width: 128px; height: auto; } .strip td { text-align: center; }
video { image-rendering: pixelated; max-width: 100%; }
pre { background: #fee; padding: 6px; white-space: pre-wrap; }
)";

}  // namespace

std::string metric_text(const std::string& name, double v) {
  if (name == "coverage_iou") return fmt("%.5f", v);
  if (name.find("percent") != std::string::npos) return fmt("%.3f %%", v);
  if (name.find("degrees") != std::string::npos) return fmt("%.3f°", v);
  if (name == "psnr") return fmt("%.1f dB", v);
  return fmt("%.3g", v);
}

std::string view_path(const Job& j) {
  return "scenes/" + j.scene_id + "/" + name_of(j.renderer) + "-" + mode_name(j.mode) + ".png";
}

const Job* find_job(const HarnessResult& r, const SceneResult& s, Renderer ren, Mode m) {
  for (std::size_t i : s.jobs)
    if (r.jobs[i].renderer == ren && r.jobs[i].mode == m && !r.jobs[i].is_export) return &r.jobs[i];
  return nullptr;
}

const PairResult* find_pair(const SceneResult& s, Renderer a, Renderer b) {
  for (const PairResult& p : s.pairs)
    if (p.a == a && p.b == b) return &p;
  return nullptr;
}

nlohmann::json summary_json(const HarnessResult& r, const HarnessOptions& o) {
  nlohmann::json j;
  j["versions"] = {{"asperity", r.versions.asperity},
                   {"povray", r.versions.povray},
                   {"blender", r.versions.blender}};
  j["settings"] = {{"longest_side", o.job.longest_side},
                   {"voxel_divisions", o.job.voxel_divisions},
                   {"pov_samples", o.job.pov_samples},
                   {"timeout_seconds", o.timeout_seconds}};
  j["wall_seconds"] = r.wall_seconds;
  j["interrupted"] = r.interrupted;
  j["failed_jobs"] = r.failed_jobs();
  j["failed_expectations"] = r.failed_expectations();
  j["passed"] = r.failed_jobs() == 0 && r.failed_expectations() == 0 && !r.interrupted;
  j["scenes"] = nlohmann::json::array();
  for (const SceneResult& s : r.scenes) {
    nlohmann::json js = {
        {"id", s.stem}, {"path", s.path}, {"title", s.title}, {"passed", s.passed()}};
    if (!s.sweep.empty()) js["sweep"] = {{"id", s.sweep}, {"point", s.point}};
    js["jobs"] = nlohmann::json::array();
    for (std::size_t i : s.jobs) {
      const Job& job = r.jobs[i];
      js["jobs"].push_back(
          {{"renderer", name_of(job.renderer)},
           {"mode", job.is_export ? "export" : mode_name(job.mode)},
           {"status", name_of(job.status)},
           {"failure", job.failure},
           {"method", job.method},
           {"wall_seconds", job.wall_seconds},
           {"cpu_seconds", job.cpu_seconds},
           {"stats", job.stats},
           {"image",
            job.ok() && !job.is_export ? fs::relative(job.image, o.output).string() : ""}});
    }
    js["comparisons"] = nlohmann::json::array();
    for (const PairResult& p : s.pairs)
      js["comparisons"].push_back({{"a", name_of(p.a)},
                                   {"b", name_of(p.b)},
                                   {"metrics", p.metrics},
                                   {"heatmaps", p.heatmaps}});
    js["expectations"] = nlohmann::json::array();
    for (const ExpectationResult& e : s.expectations)
      js["expectations"].push_back(
          {{"renderer", e.expectation.renderer},
           {"metric", e.expectation.metric},
           {"op", e.expectation.op},
           {"value", e.expectation.value},
           {"where", e.expectation.where},
           {"skipped", e.skipped},
           {"measured", e.measured},
           {"measured_value", e.measured ? nlohmann::json(e.value) : nlohmann::json()},
           {"holds", e.holds}});
    j["scenes"].push_back(js);
  }
  j["sweeps"] = nlohmann::json::array();
  for (const SweepResult& sweep : r.sweeps) j["sweeps"].push_back(sweep_json(r, sweep));
  return j;
}

namespace {

std::string metric_cell(const PairResult* p, const char* name) {
  if (!p) return "<td class=\"dim\">–</td>";
  auto it = p->metrics.find(name);
  return it == p->metrics.end() ? "<td class=\"dim\">–</td>"
                                : "<td>" + metric_text(name, it->second) + "</td>";
}

double job_seconds(const HarnessResult& r, const SceneResult& s, Renderer ren) {
  double t = 0;
  for (std::size_t i : s.jobs)
    if (r.jobs[i].renderer == ren) t += r.jobs[i].wall_seconds;
  return t;
}

// The numbers a job's cost row shows: field evaluations (asperity), function VM calls and
// trace time (POV-Ray), export time and active voxels or triangles (Blender).
std::string cost_detail(const Job& j) {
  const nlohmann::json& s = j.stats;
  std::ostringstream os;
  try {
    if (j.renderer == Renderer::Asperity && s.contains("field_evaluations"))
      os << s["field_evaluations"].get<long>() << " field evaluations ("
         << fmt("%.1f", s["evaluations_per_pixel"].get<double>()) << "/px), "
         << fmt("%.2f", s["seconds"].get<double>()) << " s rendering";
    if (j.renderer == Renderer::Povray && s.contains("povray"))
      os << s["povray"]["function_vm_calls"].get<long>() << " function VM calls, "
         << fmt("%.2f", s["povray"]["trace_seconds"].get<double>()) << " s trace"
         << (s["povray"]["holes_warning"].get<bool>() ? ", <b class=\"fail\">holes warning</b>"
                                                      : "");
    if (s.contains("df3"))
      os << s["df3"]["field_evaluations"].get<long>() << " field evaluations for "
         << s["df3"]["samples"][0].get<int>() << "×" << s["df3"]["samples"][1].get<int>() << "×"
         << s["df3"]["samples"][2].get<int>() << " samples";
    const bool blender = j.renderer == Renderer::Blender || j.renderer == Renderer::BlenderMesh;
    if (blender && s.contains("blender"))
      os << "Blender " << fmt("%.2f", s["blender"]["wall_seconds"].get<double>()) << " s";
    if (j.renderer == Renderer::BlenderMesh && s.contains("export"))
      os << fmt("%.2f", s["export"]["seconds"].get<double>()) << " s, "
         << s["export"]["field_evaluations"].get<long>() << " field evaluations, "
         << s["export"]["triangles"].get<long>() << " triangles, "
         << fmt("%.1f", s["export"]["file_bytes"].get<double>() / 1e6) << " MB";
    if (j.renderer == Renderer::Blender && s.contains("export"))
      os << fmt("%.2f", s["export"]["seconds"].get<double>()) << " s, "
         << s["export"]["field_evaluations"].get<long>() << " field evaluations, "
         << s["export"]["active_voxels"].get<long>() << " active voxels, "
         << fmt("%.1f", s["export"]["file_bytes"].get<double>() / 1e6) << " MB";
  } catch (const nlohmann::json::exception&) {
    os << "(incomplete statistics)";
  }
  return os.str();
}

}  // namespace

void write_report(const HarnessResult& r, const HarnessOptions& o) {
  fs::create_directories(o.output);
  // Depth pictures share one grey ramp per scene.
  for (const SceneResult& s : r.scenes) {
    double near = std::numeric_limits<double>::infinity(), far = -near;
    for (std::size_t i : s.jobs) {
      const Job& j = r.jobs[i];
      if (!j.ok() || j.is_export || j.mode != Mode::Depth) continue;
      const Image c = read_image(j.image);
      for (int y = 0; y < c.height; ++y)
        for (int x = 0; x < c.width; ++x)
          if (c.at(x, y)[3] > 0.5f)
            near = std::min(near, double(c.at(x, y)[4])),
            far = std::max(far, double(c.at(x, y)[4]));
    }
    for (std::size_t i : s.jobs)
      if (r.jobs[i].ok() && !r.jobs[i].is_export)
        write_view(r.jobs[i], (fs::path(o.output) / view_path(r.jobs[i])).string(), near, far);
  }

  const bool passed = r.failed_jobs() == 0 && r.failed_expectations() == 0 && !r.interrupted;
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>asperity harness "
       "report</title>\n<style>"
    << kStyle << "</style></head><body>\n";
  h << "<h1>asperity, POV-Ray and Blender: one field, three renderers</h1>\n<p>"
    << html_escape(r.versions.asperity) << " · "
    << html_escape(r.versions.povray.empty() ? "POV-Ray missing" : r.versions.povray) << " · "
    << html_escape(r.versions.blender.empty() ? "Blender missing" : r.versions.blender) << " · "
    << o.job.longest_side << " px on the longer side · Blender voxel = bounds / "
    << o.job.voxel_divisions << " · " << fmt("%.1f", r.wall_seconds) << " s</p>\n<p class=\""
    << (passed ? "pass" : "fail") << "\">" << (passed ? "PASS" : "FAIL") << ": "
    << r.jobs.size() - r.failed_jobs() << " of " << r.jobs.size() << " jobs succeeded, "
    << r.failed_expectations() << " expectations failed" << (r.interrupted ? ", interrupted" : "")
    << "</p>\n";

  // Summary table.
  h << "<table><tr><th>scene</th>";
  for (Renderer other : kOtherRenderers)
    h << "<th colspan=\"3\">asperity vs " << title_of(other) << "</th>";
  h << "<th>expectations</th><th colspan=\"" << std::size(kRenderers)
    << "\">wall seconds (all modes)</th></tr>\n<tr><th></th>";
  for (Renderer other : kOtherRenderers) {
    (void)other;
    h << "<th>coverage IoU</th><th>normal mean</th><th>depth rel. mean</th>";
  }
  h << "<th></th>";
  for (Renderer ren : kRenderers) h << "<th>" << title_of(ren) << "</th>";
  h << "</tr>\n";
  for (const SceneResult& s : r.scenes) {
    const int held = int(std::count_if(s.expectations.begin(), s.expectations.end(),
                                       [](auto& e) { return e.holds && !e.skipped; }));
    const int checked = int(std::count_if(s.expectations.begin(), s.expectations.end(),
                                          [](auto& e) { return !e.skipped; }));
    h << "<tr><td><a href=\"#" << html_escape(s.stem) << "\">" << html_escape(s.stem)
      << "</a></td>";
    for (Renderer other : kOtherRenderers) {
      const PairResult* p = find_pair(s, Renderer::Asperity, other);
      h << metric_cell(p, "coverage_iou") << metric_cell(p, "normal_mean_degrees")
        << metric_cell(p, "depth_rel_mean");
    }
    h << "<td class=\"" << (s.passed() ? "pass" : "fail") << "\">" << held << " / " << checked
      << "</td>";
    for (Renderer ren : kRenderers) h << "<td>" << fmt("%.2f", job_seconds(r, s, ren)) << "</td>";
    h << "</tr>\n";
  }
  h << "</table>\n";

  // Each sweep also gets a page of its own (sweep-ID.html), its section alone.
  for (const SweepResult& sweep : r.sweeps) {
    std::ostringstream section;
    write_sweep_section(section, r, sweep, o);
    h << section.str();
    std::ostringstream page;
    page << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>asperity "
            "sweep "
         << html_escape(sweep.id) << "</title>\n<style>" << kStyle
         << "</style></head><body>\n<p><a href=\"index.html\">the whole report</a></p>\n"
         << section.str() << "</body></html>\n";
    write_file_atomically((fs::path(o.output) / ("sweep-" + sweep.id + ".html")).string(),
                          page.str());
  }

  nlohmann::json blends = nlohmann::json::object();  // per scene instance with blends
  for (const SceneResult& s : r.scenes) {
    h << "<h2 id=\"" << html_escape(s.stem) << "\">" << html_escape(s.stem)
      << (s.title.empty() ? "" : ": ") << html_escape(s.title) << "</h2>\n<p class=\"dim\">"
      << html_escape(s.path) << "</p>\n";
    // Images: a row per mode; asperity, POV-Ray, Blender, then the two heat maps against asperity.
    h << "<div class=\"grid\"><span></span>";
    for (Renderer ren : kRenderers) h << "<span class=\"h\">" << title_of(ren) << "</span>";
    for (Renderer other : kOtherRenderers)
      h << "<span class=\"h\">asperity − " << title_of(other) << "</span>";
    h << "\n";
    for (Mode m : kHarnessModes) {
      if (std::find(o.modes.begin(), o.modes.end(), m) == o.modes.end()) continue;
      if (m == Mode::Volume && !find_job(r, s, Renderer::Asperity, m)) continue;  // no medium
      h << "<span class=\"h\">" << mode_name(m) << "</span>";
      for (Renderer ren : kRenderers) {
        const Job* j = find_job(r, s, ren, m);
        if (j && j->ok())
          h << "<img src=\"" << html_escape(view_path(*j)) << "\" alt=\"" << title_of(ren) << ", "
            << mode_name(m) << "\">";
        else
          h << "<span class=\"" << (j ? "fail" : "dim") << "\">" << (j ? "failed" : "not run")
            << "</span>";
      }
      for (Renderer other : kOtherRenderers) {
        const PairResult* p = find_pair(s, Renderer::Asperity, other);
        auto it = p ? p->heatmaps.find(mode_name(m)) : decltype(p->heatmaps.end()){};
        if (p && it != p->heatmaps.end())
          h << "<span><img src=\"" << html_escape(it->second) << "\" alt=\"difference\">"
            << colour_bar(m) << "</span>";
        else
          h << "<span class=\"dim\">–</span>";
      }
      h << "\n";
    }
    h << "</div>\n";
    // Metrics with the expectations on them.
    h << "<table><tr><th>metric</th>";
    for (Renderer other : kOtherRenderers)
      h << "<th>asperity vs " << title_of(other) << "</th><th>expected</th>";
    h << "<th>POV-Ray vs Blender</th></tr>\n";
    const bool has_volume = find_job(r, s, Renderer::Asperity, Mode::Volume) != nullptr;
    for (const char* metric : kComparisonMetrics) {
      if (!has_volume && std::string(metric).rfind("volume_", 0) == 0) continue;
      h << "<tr><td>" << metric << "</td>";
      for (Renderer other : kOtherRenderers) {
        h << metric_cell(find_pair(s, Renderer::Asperity, other), metric) << "<td>";
        for (const ExpectationResult& e : s.expectations)
          if (e.expectation.metric == metric && e.expectation.renderer == name_of(other))
            h << "<span class=\""
              << (e.skipped ? "dim"
                  : e.holds ? "pass"
                            : "fail")
              << "\" title=\"" << html_escape(e.expectation.where) << "\">"
              << html_escape(e.expectation.op) << " " << fmt("%g", e.expectation.value)
              << (e.skipped ? " (not run)"
                  : e.holds ? " ✓"
                            : " ✗")
              << "</span> ";
        h << "</td>";
      }
      h << metric_cell(find_pair(s, Renderer::Povray, Renderer::Blender), metric) << "</tr>\n";
    }
    h << "</table>\n";
    if (nlohmann::json b = write_blend_section(h, r, s, o); !b.empty()) blends[s.stem] = b;
    // Cost.
    h << "<table><tr><th>job</th><th>method</th><th>status</th><th>wall s</th><th>CPU "
         "s</th><th>work</th></tr>\n";
    for (std::size_t i : s.jobs) {
      const Job& j = r.jobs[i];
      h << "<tr><td>" << j.label() << "</td><td>" << html_escape(j.method) << "</td><td class=\""
        << (j.ok() ? "pass" : "fail") << "\">" << name_of(j.status) << "</td><td>"
        << fmt("%.2f", j.wall_seconds) << "</td><td>" << fmt("%.2f", j.cpu_seconds) << "</td><td>"
        << cost_detail(j) << "</td></tr>\n";
    }
    h << "</table>\n";
    for (std::size_t i : s.jobs)
      if (!r.jobs[i].ok())
        h << "<pre>" << r.jobs[i].label() << ": " << html_escape(r.jobs[i].failure) << "</pre>\n";
  }
  h << "</body></html>\n";
  write_file_atomically((fs::path(o.output) / "summary.json").string(),
                        summary_json(r, o).dump(2) + "\n");
  write_file_atomically((fs::path(o.output) / "blends.json").string(), blends.dump(2) + "\n");
  write_file_atomically((fs::path(o.output) / "index.html").string(), h.str());
}

void print_summary(const HarnessResult& r, std::FILE* out) {
  std::fprintf(out, "\n%-28s", "");
  for (Renderer other : kOtherRenderers)
    std::fprintf(out, " %-23s", ("asperity vs " + std::string(title_of(other))).c_str());
  std::fprintf(out, "\n%-28s", "scene");
  for (Renderer other : kOtherRenderers) {
    (void)other;
    std::fprintf(out, " %9s %13s", "IoU", "normal mean");
  }
  std::fprintf(out, " expectations\n");
  for (const SceneResult& s : r.scenes) {
    auto cell = [&](Renderer other, const char* metric, const char* f) {
      const PairResult* p = find_pair(s, Renderer::Asperity, other);
      auto it = p ? p->metrics.find(metric) : decltype(p->metrics.end()){};
      return p && it != p->metrics.end() ? fmt(f, it->second) : std::string("-");
    };
    const int held = int(std::count_if(s.expectations.begin(), s.expectations.end(),
                                       [](auto& e) { return e.holds && !e.skipped; }));
    const int checked = int(std::count_if(s.expectations.begin(), s.expectations.end(),
                                          [](auto& e) { return !e.skipped; }));
    std::fprintf(out, "%-28s", s.stem.c_str());
    for (Renderer other : kOtherRenderers)
      std::fprintf(out, " %9s %12s°", cell(other, "coverage_iou", "%.5f").c_str(),
                   cell(other, "normal_mean_degrees", "%.3f").c_str());
    std::fprintf(out, " %d/%d %s\n", held, checked, s.passed() ? "ok" : "FAIL");
    for (const ExpectationResult& e : s.expectations)
      if (!e.holds)
        std::fprintf(out, "  %s: expected %s %s %s %g, %s\n", e.expectation.where.c_str(),
                     e.expectation.renderer.c_str(), e.expectation.metric.c_str(),
                     e.expectation.op.c_str(), e.expectation.value,
                     e.measured ? ("measured " + fmt("%.6g", e.value)).c_str()
                                : "not measured (a job failed or did not run)");
  }
  for (const Job& j : r.jobs)
    if (!j.ok())
      std::fprintf(out, "job %s, %s: %s\n", j.scene_id.c_str(), j.label().c_str(),
                   j.failure.c_str());
  std::fprintf(out, "%zu jobs, %d failed; %d expectations failed; %.1f s\n", r.jobs.size(),
               r.failed_jobs(), r.failed_expectations(), r.wall_seconds);
}

}  // namespace asperity::harness
