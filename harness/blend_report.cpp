// A scene's blends in the report (docs/blends.md): for each blend node of its surface, what it
// adds (eval/bulge.h) and how smoothly its fillet meets the surfaces on asperity's render, and
// that render with each blend's added surface coloured by its distance from the contact region.
#include <cctype>
#include <filesystem>
#include <sstream>

#include "asperity/eval/bulge.h"
#include "asperity/image/image.h"
#include "asperity/render/blend_views.h"
#include "asperity/scene/scene.h"
#include "harness/report.h"

namespace asperity::harness {

namespace fs = std::filesystem;

namespace {

// The report measures on a coarser lattice than `asperity info --blends` (128): it runs on
// every blend scene of every report, Figure 4's fractal distances included.
constexpr int kReportLattice = 64;

std::string file_stem(const std::string& id) {
  std::string out = id;
  for (char& c : out)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '.') c = '-';
  return out;
}

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

}  // namespace

nlohmann::json blend_json(const BlendSite& site, const BulgeMeasure& m) {
  return {{"blend", site.description},
          {"depth", m.depth},
          {"fillet_radius", m.fillet_radius},
          {"bulge", m.bulge},
          {"thick_bulge", m.thick_bulge},
          {"bulge_at", {m.bulge_at.x, m.bulge_at.y, m.bulge_at.z}},
          {"thickness", m.thickness},
          {"added_volume", m.added_volume},
          {"added_points", m.added_points},
          {"points", m.points},
          {"spacing", m.spacing},
          {"region",
           {{"min", {m.region.lo.x, m.region.lo.y, m.region.lo.z}},
            {"max", {m.region.hi.x, m.region.hi.y, m.region.hi.z}}}},
          {"seconds", m.seconds}};
}

nlohmann::json seam_json(const SeamMeasure& s) {
  return {{"crossings", s.crossings},
          {"on_component_creases", s.on_component_creases},
          {"max_degrees", s.max_degrees},
          {"p99_degrees", s.p99_degrees}};
}

nlohmann::json write_blend_section(std::ostream& html, const HarnessResult& r, const SceneResult& s,
                                   const HarnessOptions& o) {
  nlohmann::json out = nlohmann::json::array();
  const Scene scene = load_scene(s.path, s.point);
  if (!scene.surface) return out;
  const std::vector<BlendSite> sites = find_blends(*scene.surface);
  if (sites.empty()) return out;
  std::vector<BulgeMeasure> measures;
  for (const BlendSite& site : sites)
    measures.push_back(measure_bulge(site, scene.bounds, {.resolution = kReportLattice}));

  // asperity's own render of the surface (its Z and status channels): the heat picture and
  // the seams.
  const Job* shaded = find_job(r, s, Renderer::Asperity, Mode::Shaded);
  std::optional<Image> render;
  if (shaded && shaded->ok()) render = read_image((fs::path(shaded->dir) / "render.exr").string());
  std::string heat;
  std::optional<SurfaceHits> hits;
  if (render) {
    hits.emplace(*scene.surface, scene.view(), *render);
    fs::create_directories(fs::path(o.output) / "blends");
    heat = "blends/" + file_stem(s.stem) + "-heat.png";
    write_image(bulge_heat(sites, measures, *hits, *render), (fs::path(o.output) / heat).string());
  }

  html << "<h3>Blends</h3>\n<p class=\"dim\">What each blend adds outside both operands "
          "(docs/blends.md): its depth T, the fillet radius ρ = T/(1 − 1/√2), its bulge (the "
          "largest distance of the added material from the contact region, the points within ρ "
          "of both surfaces) and the same for material at least T/4 thick, on a lattice of "
       << kReportLattice
       << " points along its region; the seam is the normal's largest jump across the edge of "
          "the blend's band on asperity's render.</p>\n";
  html << "<table><tr><th>blend</th><th>depth T</th><th>fillet ρ</th><th>bulge</th><th>thick "
          "bulge</th><th>volume</th><th>lattice spacing</th><th>seam jump</th></tr>\n";
  for (std::size_t k = 0; k < sites.size(); ++k) {
    const BulgeMeasure& m = measures[k];
    nlohmann::json b = blend_json(sites[k], m);
    std::string seam_text = "–";
    if (render) {
      const SeamMeasure seam = seam_continuity(*scene.surface, sites[k], *hits);
      b["seam"] = seam_json(seam);
      seam_text = number(seam.max_degrees) + "° (" + std::to_string(seam.crossings) + " crossings)";
    }
    html << "<tr><td>" << html_escape(sites[k].description) << "</td><td>" << number(m.depth)
         << "</td><td>" << number(m.fillet_radius) << "</td><td>" << number(m.bulge) << "</td><td>"
         << number(m.thick_bulge) << "</td><td>" << number(m.added_volume) << "</td><td>"
         << number(m.spacing) << "</td><td>" << seam_text << "</td></tr>\n";
    out.push_back(b);
  }
  html << "</table>\n";
  if (!heat.empty())
    html << "<p><img src=\"" << html_escape(heat)
         << "\" alt=\"where the blends add material\"><br><span class=\"dim\">blue: added within "
            "the contact region (what a rolling ball of radius ρ adds); yellow to red: beyond "
            "it, up to the bulge</span></p>\n";
  return out;
}

}  // namespace asperity::harness
