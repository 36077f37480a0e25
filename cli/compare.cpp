// asperity compare a.exr b.exr [-o diff.png]: coverage, colour (OpenImageIO's compare),
// normals and depth of two renders, with idiff's exit status (kCompare* below).
#include <cstdio>
#include <iostream>
#include <memory>

#include "asperity/image/compare.h"
#include "asperity/image/image.h"
#include "cli/commands.h"

namespace asperity::cli {

namespace {

struct CompareArgs {
  std::string a, b, diff, normals_a = "auto", normals_b = "auto";
  CompareThresholds thresholds;
  bool json = false;
};

NormalSource parse_normal_source(const std::string& s, const Image& img) {
  if (s == "auto") return normal_source_of(img);
  if (s == "aov") return NormalSource::Aov;
  if (s == "rgb") return NormalSource::Rgb;
  if (s == "none") return NormalSource::None;
  throw UsageError("normals must be auto, aov, rgb or none, not '" + s + "'");
}

// OpenImageIO's idiff's exit status, so that scripts written for idiff read ours.
constexpr int kCompareOk = 0, kCompareWarning = 1, kCompareFailure = 2, kCompareSizeMismatch = 3,
              kCompareFileError = 4;

int compare_cmd(const CompareArgs& a) {
  Image ia, ib;
  try {
    ia = read_image(a.a);
    ib = read_image(a.b);
  } catch (const std::runtime_error& e) {
    std::cerr << "asperity: error: " << e.what() << '\n';
    return kCompareFileError;
  }
  if (ia.width != ib.width || ia.height != ib.height) {
    std::cerr << "asperity: error: the images differ in size: " << a.a << " is " << ia.width << "x"
              << ia.height << ", " << a.b << " " << ib.width << "x" << ib.height << '\n';
    return kCompareSizeMismatch;
  }
  ImageComparison c;
  try {
    c = compare_images(ia, ib, a.thresholds, parse_normal_source(a.normals_a, ia),
                       parse_normal_source(a.normals_b, ib));
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  if (!a.diff.empty()) write_image(difference_image(ia, ib), a.diff);
  if (a.json) {
    nlohmann::json j = {{"a", a.a},
                        {"b", a.b},
                        {"pixels", c.pixels},
                        {"coverage_iou", c.coverage_iou},
                        {"coverage_differ", c.coverage_differ},
                        {"rmse", c.rmse},
                        {"psnr", c.psnr},
                        {"max_error", c.max_error},
                        {"fail_pixels", c.fail_pixels},
                        {"fail_percent", c.fail_percent},
                        {"warn_pixels", c.warn_pixels},
                        {"passed", c.passed},
                        {"warned", c.warned}};
    if (c.has_normals)
      j["normal_degrees"] = {{"mean", c.normal_mean},
                             {"median", c.normal_median},
                             {"p99", c.normal_p99},
                             {"max", c.normal_max}};
    if (c.has_depth) j["depth_relative"] = {{"mean", c.depth_rel_mean}, {"max", c.depth_rel_max}};
    std::cout << j.dump(2) << '\n';
  } else {
    std::printf("coverage   IoU %.6f, %ld of %ld pixels differ (a covers %ld, b %ld)\n",
                c.coverage_iou, c.coverage_differ, c.pixels, c.covered_a, c.covered_b);
    std::printf(
        "colour     RMSE %.6g, PSNR %.2f dB, max %.6g; %ld pixels (%.3f %%) over failthresh %g\n",
        c.rmse, c.psnr, c.max_error, c.fail_pixels, c.fail_percent, a.thresholds.failthresh);
    if (c.has_normals)
      std::printf("normals    mean %.4f deg, median %.4f, p99 %.4f, max %.4f (pixels both cover)\n",
                  c.normal_mean, c.normal_median, c.normal_p99, c.normal_max);
    if (c.has_depth)
      std::printf("depth      relative error mean %.3g, max %.3g\n", c.depth_rel_mean,
                  c.depth_rel_max);
    std::printf("%s\n", !c.passed ? "FAIL" : c.warned ? "WARNING" : "PASS");
  }
  return !c.passed ? kCompareFailure : c.warned ? kCompareWarning : kCompareOk;
}

}  // namespace

std::vector<Command> add_compare(CLI::App& app) {
  auto a = std::make_shared<CompareArgs>();
  CLI::App* cmd =
      app.add_subcommand("compare",
                         "compare two images: coverage, colour (OpenImageIO's compare), "
                         "normals and depth; exit status as idiff's: 0 agree, 1 warning, "
                         "2 failure (or bad options), 3 sizes differ, 4 a file cannot be read");
  cmd->add_option("a", a->a, "first image (.exr or .png)")->required();
  cmd->add_option("b", a->b, "second image")->required();
  cmd->add_option("-o,--diff", a->diff, "write a difference picture (.png or .exr)");
  cmd->add_option("--failthresh", a->thresholds.failthresh,
                  "a channel differing by more fails its pixel (0.02)");
  cmd->add_option("--failpercent", a->thresholds.failpercent,
                  "fail when more than this % of pixels fail (1)");
  cmd->add_option("--hardfail", a->thresholds.hardfail,
                  "fail when any channel differs by more (off)");
  cmd->add_option("--warnthresh", a->thresholds.warnthresh,
                  "a channel differing by more warns for its pixel (0.004)");
  cmd->add_option("--warnpercent", a->thresholds.warnpercent,
                  "warn when more than this % of pixels warn (0)");
  cmd->add_option("--normals-a", a->normals_a,
                  "where a keeps normals: auto (N.X.. if present, else RGB), aov, rgb, none");
  cmd->add_option("--normals-b", a->normals_b, "the same for b");
  cmd->add_flag("--json", a->json, "machine-readable output");
  return {{cmd, [a] { return compare_cmd(*a); }}};
}

}  // namespace asperity::cli
