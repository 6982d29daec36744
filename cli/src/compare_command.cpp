// quadrics compare A B: coverage, normals and color of two renders of the same view, B being the
// reference. Runs in the quadrics-render helper, as it reads images.
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "commands.hpp"
#include "image_io/image_io.hpp"
#include "renderer/compare.hpp"
#include "util/error.hpp"

namespace quadrics::cli {

namespace {

struct CompareArgs {
  std::string a, b;
  std::optional<double> max_holes, max_extras, max_disagreement, max_normal_angle, min_psnr;
};

// Prints every measure, then fails (exit 1) naming each threshold exceeded, all in one message, so
// one run shows everything that is off. A threshold on a measure the images cannot give
// (coverage or normals of PNGs) is an error, not a silent pass.
void run(const CompareArgs& args) {
  const renderer::ImageFile a = image_io::read_image(args.a);
  const renderer::ImageFile b = image_io::read_image(args.b);
  if (a.fb.width != b.fb.width || a.fb.height != b.fb.height)
    fail("compare: " + args.a + " vs " + args.b,
         "image sizes differ (" + std::to_string(a.fb.width) + "x" + std::to_string(a.fb.height) +
             " vs " + std::to_string(b.fb.width) + "x" + std::to_string(b.fb.height) + ")");
  const renderer::CompareResult r = compare_images(a, b);
  std::printf("pixels: %zu (%dx%d)\n", r.pixels, a.fb.width, a.fb.height);
  if (r.has_coverage) {
    std::printf("covered: A %zu, B %zu\n", r.covered_a, r.covered_b);
    std::printf("holes: %zu (%.6f of B's covered pixels)\n", r.holes, r.hole_fraction);
    std::printf("extras: %zu (%.6f of B's covered pixels)\n", r.extras, r.extra_fraction);
  } else {
    std::printf("coverage: n/a (both images need an alpha channel, e.g. EXR renders)\n");
  }
  if (r.has_normals)
    std::printf(
        "normal angle: mean %.4f deg, max %.4f deg over %zu pixels, %zu (%.4f%%) over %g deg\n",
        r.mean_normal_angle, r.max_normal_angle, r.normal_pixels, r.far_normal_pixels,
        100 * r.far_normal_fraction, renderer::kFarNormalDegrees);
  else
    std::printf("normal angle: n/a (both images need N.x N.y N.z channels, e.g. EXR renders)\n");
  std::printf(
      "psnr: %.3f dB (%s)\n", r.psnr,
      r.display_colours ? "sRGB colour over the background, as PNG holds it" : "linear colour");

  std::string failures;
  auto over = [&](const char* what, double value, const std::optional<double>& limit) {
    if (limit && !(value <= *limit))
      failures += std::string(failures.empty() ? "" : "; ") + what + " " + std::to_string(value) +
                  " > " + std::to_string(*limit);
  };
  auto need = [&](bool have, const char* option, const char* what) {
    if (!have) fail("compare", std::string(option) + " needs " + what + " in both images");
  };
  if (args.max_holes || args.max_extras || args.max_disagreement)
    need(r.has_coverage, "--max-holes/--max-extras/--max-disagreement", "alpha");
  if (args.max_normal_angle) need(r.has_normals, "--max-normal-angle", "normals");
  over("holes", r.hole_fraction, args.max_holes);
  over("extras", r.extra_fraction, args.max_extras);
  over("holes+extras", r.hole_fraction + r.extra_fraction, args.max_disagreement);
  over("mean normal angle", r.mean_normal_angle, args.max_normal_angle);
  if (args.min_psnr && !(r.psnr >= *args.min_psnr))
    failures += std::string(failures.empty() ? "" : "; ") + "psnr " + std::to_string(r.psnr) +
                " < " + std::to_string(*args.min_psnr);
  if (!failures.empty()) fail("compare", args.a + " vs " + args.b + ": " + failures);
}

}  // namespace

void add_compare_command(CLI::App& app) {
  auto args = std::make_shared<CompareArgs>();
  CLI::App* cmd =
      app.add_subcommand("compare", "Compare two renders of the same view (B is the reference)");
  cmd->add_option("a", args->a, "Image to check (e.g. the quadric model's render)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("b", args->b, "Reference image (e.g. the ground-truth mesh's render)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--max-holes", args->max_holes,
                  "Fail if holes (covered in B only) exceed this fraction of B's covered pixels")
      ->check(non_negative_number());
  cmd->add_option("--max-extras", args->max_extras,
                  "Fail if extras (covered in A only) exceed this fraction of B's covered pixels")
      ->check(non_negative_number());
  cmd->add_option("--max-disagreement", args->max_disagreement,
                  "Fail if holes + extras exceed this fraction")
      ->check(non_negative_number());
  cmd->add_option("--max-normal-angle", args->max_normal_angle,
                  "Fail if the mean normal angle exceeds DEG degrees")
      ->check(non_negative_number());
  cmd->add_option("--min-psnr", args->min_psnr, "Fail if the color PSNR is below DB")
      ->check(finite_number());
  cmd->callback([args] { run(*args); });
}

}  // namespace quadrics::cli
