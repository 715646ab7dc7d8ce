// `machtex split PHOTO --out DIR`: the frequency split of one photograph, written as the paper's
// Figure 4 (t, t_n, t_m, the edge map and the region mask).

#include <cmath>
#include <cstdio>
#include <algorithm>
#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "bake/cli/bake_flags.h"
#include "bake/cli/commands.h"
#include "bake/frequency_split.h"
#include "runtime/file_util.h"
#include "runtime/io/image_io.h"

namespace machtex::cli {

namespace {

struct SplitArgs {
  std::string photo;
  std::string out;
  SplitOptions options;
};

// t_m for viewing: 0.5 + 0.5 t_m / max|t_m| per channel (mid-grey = 0), alpha dropped.
Image visualise_t_m(const Image& t_m, float max_abs) {
  const int c = t_m.channels == 4 ? 3 : t_m.channels;
  Image v(t_m.width, t_m.height, c, 0.5f);
  if (max_abs <= 0.f) return v;
  for (size_t p = 0; p < t_m.pixel_count(); ++p)
    for (int k = 0; k < c; ++k)
      v.pixels[p * c + k] = 0.5f + 0.5f * t_m.pixels[p * t_m.channels + k] / max_abs;
  return v;
}

// validate()'s message names the option field; say which flag sets it.
Status validate_flags(const SplitOptions& options) {
  Status s = validate(options);
  if (s) return s;
  static const std::pair<const char*, const char*> kFlags[] = {
      {"sigma_e", "--sigma-e"},           {"edge_threshold", "--edge-threshold"},
      {"sigma_g", "--sigma-g"},           {"region_radius", "--region"},
      {"feather", "--feather"},           {"pixels_per_degree", "--pixels-per-degree"},
      {"cutoff_cycles_per_degree", "--cutoff"}};
  if (s.message().find("given together") != std::string::npos) return s.prefix("--pixels-per-degree, --cutoff");
  for (const auto& [field, flag] : kFlags)
    if (s.message().rfind(field, 0) == 0) return s.prefix(flag);
  return s;
}

Status run_split(const SplitArgs& args) {
  MACHTEX_RETURN_IF_ERROR(validate_flags(args.options));
  auto photo = read_image_linear(args.photo);
  if (!photo) return photo.status();
  if (photo->channels == 2) {
    photo = read_image_linear(args.photo, 4);
    if (!photo) return photo.status();
  }
  auto split = frequency_split(*photo, args.options);
  if (!split) return Status(split.status()).prefix(args.photo);

  const Image& t = *photo;
  const SplitResult& s = *split;
  const size_t n = t.pixel_count();
  const int colour = t.channels == 4 ? 3 : t.channels;
  float max_abs = 0.f;
  for (size_t p = 0; p < n; ++p)
    for (int k = 0; k < colour; ++k) max_abs = std::max(max_abs, std::fabs(s.t_m.pixels[p * t.channels + k]));
  size_t edge_pixels = 0, region_pixels = 0;
  Image edges(t.width, t.height, 1);
  for (size_t p = 0; p < n; ++p) {
    edge_pixels += s.edges[p] != 0;
    region_pixels += s.alpha.pixels[p] > 0.f;
    edges.pixels[p] = s.edges[p] ? 1.f : 0.f;
  }

  MACHTEX_RETURN_IF_ERROR(make_directories(args.out));
  // Every image goes to a temporary name first; they are renamed into place only when all were
  // written, so a failure leaves nothing behind.
  struct Output {
    std::string name;
    Image image;
    bool linear;  // sRGB-encode on write (photographs) or write the values as they are
  };
  std::vector<Output> outputs;
  outputs.push_back({"t.png", t, true});
  outputs.push_back({"t_n.png", s.t_n, true});
  outputs.push_back({"t_m.png", visualise_t_m(s.t_m, max_abs), false});
  outputs.push_back({"edges.png", std::move(edges), false});
  outputs.push_back({"alpha.png", s.alpha, false});
  std::vector<std::pair<std::string, std::string>> written;  // (temporary, final)
  auto discard = [&] {
    std::error_code ec;
    for (const auto& w : written) std::filesystem::remove(w.first, ec);
  };
  for (const Output& o : outputs) {
    const std::string final_path = join_path(args.out, o.name);
    const std::string tmp = temporary_path_for(final_path) + ".png";
    const Status st = o.linear ? write_image_linear(tmp, o.image) : write_image_raw8(tmp, o.image);
    if (!st) {
      discard();
      return Status::error(final_path + ": cannot write (" + st.message() + ")");
    }
    written.emplace_back(tmp, final_path);
  }
  for (size_t i = 0; i < written.size(); ++i) {
    const Status st = commit_temporary(written[i].first, written[i].second);
    if (!st) {
      std::error_code ec;
      for (size_t j = i + 1; j < written.size(); ++j) std::filesystem::remove(written[j].first, ec);
      return st;
    }
  }

  std::printf("%s %dx%d -> %s: edges %.2f%% of pixels, region %.1f%% (alpha > 0), max |t_m| %.3f "
              "(sigma_e %.3g px, threshold %.3g, sigma_g %.3g px, region %.3g + feather %.3g px)\n",
              args.photo.c_str(), t.width, t.height, args.out.c_str(), 100.0 * edge_pixels / double(n),
              100.0 * region_pixels / double(n), max_abs, s.sigma_e, args.options.edge_threshold,
              args.options.sigma_g, s.region_radius, s.feather);
  return Status::ok();
}

}  // namespace

void add_split_command(CLI::App& app, Context& ctx) {
  auto args = std::make_shared<SplitArgs>();
  auto* cmd = app.add_subcommand(
      "split",
      "Frequency split of one photograph (paper §7, Fig. 4). Writes DIR/t.png (the photo), "
      "t_n.png (low frequencies: blurred near edges), t_m.png (t - t_n, signed; shown as "
      "0.5 + 0.5 t_m / max|t_m| per channel, so mid-grey = 0, scaled by the max |t_m| printed in "
      "the summary), edges.png (Marr-Hildreth edge map) and alpha.png (the feathered region).");
  cmd->add_option("photo", args->photo, "input photograph (any format OpenImageIO reads)")->required();
  cmd->add_option("--out", args->out, "output folder (created if needed)")->required();
  SplitOptions& o = args->options;
  add_split_flags(cmd, &o);
  cmd->add_option("--pixels-per-degree", o.pixels_per_degree,
                  "viewing condition: pixels per degree of visual angle; with --cutoff, derives "
                  "sigma_e (0 = off)");
  cmd->add_option("--cutoff", o.cutoff_cycles_per_degree,
                  "viewing condition: the eye's cut-off, cycles per degree (0 = off)");
  cmd->callback([&ctx, args] { ctx.exit_code = report("split", run_split(*args)); });
}

}  // namespace machtex::cli
