// A sweep's section of the report: how each metric moves with the swept parameter (gnuplot),
// the images of every point side by side, and for an animation its frames as videos (ffmpeg).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "asperity/image/image.h"
#include "asperity/util/files.h"
#include "asperity/util/process.h"
#include "harness/report.h"

namespace asperity::harness {

namespace fs = std::filesystem;

namespace {

// One plotted series: a metric of a renderer pair, over the sweep's points.
struct Series {
  std::string metric;
  Renderer a, b;
  std::vector<double> values;  // NaN where that point has no figure (a job failed)
};

std::vector<Series> collect_series(const HarnessResult& r, const SweepResult& sweep) {
  std::vector<Series> out;
  for (const char* metric : kComparisonMetrics)
    for (auto [a, b] : kComparedPairs) {
      Series s{metric, a, b, {}};
      bool any = false;
      for (std::size_t k : sweep.points) {
        const PairResult* p = find_pair(r.scenes[k], a, b);
        const auto it = p ? p->metrics.find(metric) : decltype(p->metrics.end()){};
        const bool has = p && it != p->metrics.end() && std::isfinite(it->second);
        s.values.push_back(has ? it->second : std::nan(""));
        any |= has;
      }
      if (any) out.push_back(std::move(s));
    }
  return out;
}

std::string gnuplot_text(const std::string& t) {  // inside a gnuplot double-quoted string
  std::string out;
  for (char c : t) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out;
}

// metrics.tsv (x, label, one column per series) and plot.gp, which draws one SVG per metric.
// Returns the SVG files' names, by metric.
std::vector<std::pair<std::string, std::string>> write_plot_inputs(
    const HarnessResult& r, const SweepResult& sweep, const std::vector<Series>& series,
    const fs::path& dir) {
  // One swept parameter (or a zip, led by the first): the axis is its value; a product of
  // several: the point's index, labelled.
  const bool numeric_axis = sweep.names.size() == 1;
  std::ostringstream tsv;
  tsv << "# " << (numeric_axis ? sweep.names[0] : "point") << "\tlabel";
  for (const Series& s : series)
    tsv << '\t' << s.metric << ':' << name_of(s.a) << '-' << name_of(s.b);
  tsv << '\n';
  for (std::size_t i = 0; i < sweep.points.size(); ++i) {
    const SceneResult& scene = r.scenes[sweep.points[i]];
    tsv << (numeric_axis ? exact_number_text(scene.point.at(sweep.names[0])) : std::to_string(i))
        << '\t' << sweep_point_label(sweep.names, scene.point);
    for (const Series& s : series)
      tsv << '\t'
          << (std::isnan(s.values[i]) ? std::string("NaN") : exact_number_text(s.values[i]));
    tsv << '\n';
  }
  write_file_atomically((dir / "metrics.tsv").string(), tsv.str());

  std::ostringstream gp;
  gp << "# gnuplot plot.gp draws one SVG per metric from metrics.tsv\n"
        "set terminal svg size 400,290 noenhanced font \"DejaVu Sans,11\" background \"white\"\n"
        "set datafile separator \"\\t\"\nset datafile missing \"NaN\"\n"
        "set grid\nset key below horizontal\nset format y \"%.4g\"\nset offsets graph 0.04, graph "
        "0.04, graph 0.08, graph 0.08\n"
     << "set xlabel \"" << gnuplot_text(numeric_axis ? sweep.names[0] : "point") << "\"\n";
  if (!numeric_axis) gp << "set xtics rotate by -30\n";
  std::vector<std::pair<std::string, std::string>> files;
  for (std::size_t k = 0; k < series.size();) {
    const std::string metric = series[k].metric;
    const std::string file = metric + ".svg";
    files.push_back({metric, file});
    gp << "set output \"" << file << "\"\nset title \"" << gnuplot_text(metric)
       << ": asperity vs each\"\nplot ";
    for (bool first = true; k < series.size() && series[k].metric == metric; ++k, first = false) {
      const std::size_t column = 3 + k;
      gp << (first ? "" : ", ") << "\"metrics.tsv\" using 1:" << column
         << (numeric_axis ? "" : ":xtic(2)") << " with linespoints pt 7 ps 0.6 title \""
         << gnuplot_text(series[k].a == Renderer::Asperity
                             ? title_of(series[k].b)  // (the title says "asperity vs")
                             : std::string(title_of(series[k].a)) + " vs " + title_of(series[k].b))
         << "\"";
    }
    gp << "\n";
  }
  gp << "unset output\n";
  write_file_atomically((dir / "plot.gp").string(), gp.str());
  return files;
}

// The modes the sweep's points were rendered in, in the page's order.
std::vector<Mode> modes_run(const HarnessResult& r, const SweepResult& sweep) {
  std::vector<Mode> out;
  for (Mode m : kHarnessModes)
    for (std::size_t k : sweep.points)
      if (find_job(r, r.scenes[k], Renderer::Asperity, m) ||
          find_job(r, r.scenes[k], Renderer::Povray, m)) {
        out.push_back(m);
        break;
      }
  return out;
}

// An animation's frames, the renderers side by side on grey, as a WebM video (VP9): frames
// are composed from the report's pictures of each job into a scratch folder, then encoded.
// Returns an error text, or "" when the video was written.
std::string write_video(const HarnessResult& r, const SweepResult& sweep, Mode m,
                        const std::string& report_dir, const fs::path& video) {
  const fs::path frames = video.parent_path() / (video.stem().string() + ".frames");
  fs::remove_all(frames);
  fs::create_directories(frames);
  constexpr int kGap = 4;
  int frame = 0;
  for (std::size_t k : sweep.points) {
    std::vector<Image> row;
    int width = 0, height = 0;
    for (Renderer ren : kRenderers) {
      const Job* j = find_job(r, r.scenes[k], ren, m);
      if (!j) continue;
      Image v = j->ok() ? read_image((fs::path(report_dir) / view_path(*j)).string())
                        : Image(1, 1, {"R", "G", "B", "A"});  // a failed frame: grey
      width += v.width + (row.empty() ? 0 : kGap);
      height = std::max(height, v.height);
      row.push_back(std::move(v));
    }
    if (row.empty()) continue;
    Image out(width, height, {"R", "G", "B"});
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x)
        for (int c = 0; c < 3; ++c) out.at(x, y)[c] = 0.5f;
    int left = 0;
    for (const Image& v : row) {
      for (int y = 0; y < v.height; ++y)
        for (int x = 0; x < v.width; ++x) {
          const float* p = v.at(x, y);
          for (int c = 0; c < 3; ++c)  // over the grey, by the picture's alpha
            out.at(left + x, y)[c] = p[c] * p[3] + 0.5f * (1 - p[3]);
        }
      left += v.width + kGap;
    }
    char name[32];
    std::snprintf(name, sizeof name, "%04d.png", ++frame);
    write_image(out, (frames / name).string());
  }
  const fs::path partial = video.parent_path() / (video.stem().string() + ".partial.webm");
  const ProcessResult p = run_process({"ffmpeg",
                                       "-nostdin",
                                       "-y",
                                       "-loglevel",
                                       "error",
                                       "-framerate",
                                       "6",
                                       "-i",
                                       (frames / "%04d.png").string(),
                                       "-vf",
                                       "pad=ceil(iw/2)*2:ceil(ih/2)*2",
                                       "-c:v",
                                       "libvpx-vp9",
                                       "-b:v",
                                       "0",
                                       "-crf",
                                       "30",
                                       "-pix_fmt",
                                       "yuv420p",
                                       "-f",
                                       "webm",
                                       partial.string()},
                                      video.parent_path().string(), 300);
  fs::remove_all(frames);
  if (p.not_found) return "ffmpeg is not installed: no video";
  if (p.exit_status != 0) {
    fs::remove(partial);
    return "ffmpeg failed:" + last_lines(p.output, 4);
  }
  fs::rename(partial, video);
  return "";
}

// An animation's VDB exports as one numbered sequence, <stem>_0001.vdb …, the form Blender's
// volume import reads as one object over the frames: hard links to the exports (copies where
// the file system has none). Returns the sequence's first file, or "" when no export ran.
std::string link_vdb_sequence(const HarnessResult& r, const SweepResult& sweep,
                              const fs::path& dir) {
  const fs::path seq = dir / "vdb";
  fs::remove_all(seq);
  std::string first;
  int frame = 0;
  for (std::size_t k : sweep.points) {
    ++frame;
    for (std::size_t i : r.scenes[k].jobs) {
      const Job& j = r.jobs[i];
      if (!(j.is_export && j.renderer == Renderer::Blender && j.ok())) continue;
      char name[32];
      std::snprintf(name, sizeof name, "_%04d.vdb", frame);
      const fs::path to = seq / (fs::path(j.product).stem().string() + name);
      fs::create_directories(seq);
      std::error_code ec;
      fs::create_hard_link(j.product, to, ec);
      if (ec) fs::copy_file(j.product, to, fs::copy_options::overwrite_existing);
      if (first.empty()) first = to.string();
    }
  }
  return first;
}

}  // namespace

nlohmann::json sweep_json(const HarnessResult& r, const SweepResult& sweep) {
  nlohmann::json j = {{"id", sweep.id},
                      {"path", sweep.path},
                      {"title", sweep.title},
                      {"parameters", sweep.names},
                      {"animation", sweep.animation},
                      {"metrics", "sweeps/" + sweep.id + "/metrics.tsv"}};
  j["points"] = nlohmann::json::array();
  for (std::size_t k : sweep.points)
    j["points"].push_back({{"scene", r.scenes[k].stem},
                           {"values", r.scenes[k].point},
                           {"passed", r.scenes[k].passed()}});
  return j;
}

void write_sweep_section(std::ostream& h, const HarnessResult& r, const SweepResult& sweep,
                         const HarnessOptions& o) {
  const std::string rel = "sweeps/" + sweep.id;
  const fs::path dir = fs::path(o.output) / rel;
  fs::create_directories(dir);
  h << "<h2 id=\"sweep-" << html_escape(sweep.id) << "\">sweep " << html_escape(sweep.id)
    << (sweep.title.empty() ? "" : ": ") << html_escape(sweep.title) << "</h2>\n<p class=\"dim\">"
    << html_escape(sweep.path) << " · <a href=\"sweep-" << html_escape(sweep.id)
    << ".html\">its own page</a> · " << sweep.points.size() << " points over ";
  for (std::size_t i = 0; i < sweep.names.size(); ++i)
    h << (i ? ", " : "") << html_escape(sweep.names[i]);
  h << " · numbers in <a href=\"" << html_escape(rel) << "/metrics.tsv\">metrics.tsv</a></p>\n";

  // Points: each links to its own section, with its verdict.
  h << "<p>";
  for (std::size_t k : sweep.points) {
    const SceneResult& s = r.scenes[k];
    h << "<a class=\"" << (s.passed() ? "pass" : "fail") << "\" href=\"#" << html_escape(s.stem)
      << "\">" << html_escape(sweep_point_label(sweep.names, s.point)) << "</a> ";
  }
  h << "</p>\n";

  // Plots.
  const std::vector<Series> series = collect_series(r, sweep);
  if (!series.empty()) {
    const auto files = write_plot_inputs(r, sweep, series, dir);
    for (const auto& [metric, file] : files) fs::remove(dir / file);  // no stale plot
    const ProcessResult p = run_process({"gnuplot", "plot.gp"}, dir.string(), 120);
    if (p.not_found || p.exit_status != 0) {
      h << "<p class=\"fail\">"
        << (p.not_found ? "gnuplot is not installed: no plots"
                        : "gnuplot failed: " + html_escape(last_lines(p.output, 4)))
        << " (the numbers are in metrics.tsv)</p>\n";
    } else {
      h << "<div class=\"plots\">";
      for (const auto& [metric, file] : files)
        h << "<img src=\"" << html_escape(rel + "/" + file) << "\" alt=\"" << html_escape(metric)
          << " against " << html_escape(sweep.names[0]) << "\">";
      h << "</div>\n";
    }
  }

  if (sweep.animation) {
    const std::string first = link_vdb_sequence(r, sweep, dir);
    if (!first.empty())
      h << "<p>Blender's volumes of the frames as one sequence: <a href=\""
        << html_escape(rel + "/vdb/" + fs::path(first).filename().string()) << "\">"
        << html_escape(rel + "/vdb/") << "</a> (File › Import › OpenVDB, the first file)</p>\n";
  }

  // Image strips: a row per renderer, a column per point, a table per mode.
  for (Mode m : modes_run(r, sweep)) {
    h << "<table class=\"strip\"><tr><th>" << mode_name(m) << "</th>";
    for (std::size_t k : sweep.points)
      h << "<th>" << html_escape(sweep_point_label(sweep.names, r.scenes[k].point)) << "</th>";
    h << "</tr>\n";
    for (Renderer ren : kRenderers) {
      std::ostringstream row;
      bool any = false;
      for (std::size_t k : sweep.points) {
        const Job* j = find_job(r, r.scenes[k], ren, m);
        any |= j != nullptr;
        if (j && j->ok())
          row << "<td><img src=\"" << html_escape(view_path(*j)) << "\" alt=\"" << title_of(ren)
              << "\"></td>";
        else
          row << "<td class=\"" << (j ? "fail" : "dim") << "\">" << (j ? "failed" : "–") << "</td>";
      }
      if (any) h << "<tr><td>" << title_of(ren) << "</td>" << row.str() << "</tr>\n";
    }
    h << "</table>\n";
    if (!sweep.animation) continue;
    const std::string video = rel + "/" + mode_name(m) + ".webm";
    const std::string error = write_video(r, sweep, m, o.output, fs::path(o.output) / video);
    if (error.empty()) {
      h << "<p><video src=\"" << html_escape(video)
        << "\" controls loop muted></video><br><span class=\"dim\">" << mode_name(m)
        << ", left to right:";
      for (Renderer ren : kRenderers)
        if (find_job(r, r.scenes[sweep.points.front()], ren, m)) h << " " << title_of(ren);
      h << "</span></p>\n";
    } else {
      h << "<p class=\"fail\">" << html_escape(error) << "</p>\n";
    }
  }
}

}  // namespace asperity::harness
