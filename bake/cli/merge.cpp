// machtex merge PART... --out FILE [--json FILE]: the reduce of a sharded bake's exposure parts
// into a gains part, or the merge of its samples parts into the asset (bake/sharded.h).

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "bake/cli/bake_command.h"
#include "bake/cli/commands.h"
#include "bake/sharded.h"
#include "runtime/file_util.h"

namespace machtex::cli {

namespace {

using json = nlohmann::json;

struct MergeArgs {
  std::vector<std::string> parts;
  std::string out, json;
  std::string keep_free = "0";
};

json stamp_json(const FileStamp& s) { return {{"path", s.path}, {"bytes", s.bytes}, {"mtime_ns", s.mtime_ns}}; }

Result<json> read_record(const std::string& path) {
  std::error_code ec;
  if (path.empty() || !std::filesystem::exists(path, ec)) return Status::error("no record");
  auto text = read_text_file(path);
  if (!text) return text.status();
  json j = json::parse(*text, nullptr, false);
  if (!j.is_object() || !j.contains("asset") || !j.contains("origin")) return Status::error(path + ": not a merge record");
  return j;
}

bool asset_unchanged(const json& record) {
  try {
    const json& a = record.at("asset");
    auto now = stamp_file(a.at("path").get<std::string>());
    return now && now->bytes == a.at("bytes").get<uint64_t>() && now->mtime_ns == a.at("mtime_ns").get<int64_t>();
  } catch (const json::exception&) {
    return false;
  }
}

// The merge is current when the record names this asset, unchanged, made from these very parts.
bool merge_is_current(const MergeArgs& args) {
  auto record = read_record(args.json);
  if (!record || !asset_unchanged(*record)) return false;
  try {
    std::error_code ec;
    if (std::filesystem::absolute((*record)["asset"]["path"].get<std::string>(), ec) != std::filesystem::absolute(args.out, ec))
      return false;
    std::vector<std::pair<std::string, std::string>> recorded, now;
    for (const json& p : (*record)["origin"].at("parts")) recorded.emplace_back(p.at(0).get<std::string>(), p.at(1).get<std::string>());
    for (const std::string& p : args.parts) {
      auto d = part_digest(p);
      if (!d) return false;
      now.emplace_back(p, *d);
    }
    std::sort(recorded.begin(), recorded.end());
    std::sort(now.begin(), now.end());
    return recorded == now;
  } catch (const json::exception&) {
    return false;
  }
}

int run_reduce(const MergeArgs& args) {
  const std::string cmd = "merge";
  StepReport rep;
  Status s = reduce_exposure_parts(args.parts, args.out, &rep);
  if (!s) return report_error(cmd, s.message());
  if (rep.skipped)
    std::printf("%s is up to date (the reduce of these parts), skipped\n", args.out.c_str());
  else
    std::printf("gains %s: the reduce of %zu exposure parts (%zu observations) in %.2f s\n", args.out.c_str(),
                args.parts.size(), rep.observations, rep.seconds);
  if (!args.json.empty()) {
    const json j = {{"step", "reduce"},          {"output", args.out},       {"skipped", rep.skipped},
                    {"seconds", rep.seconds},    {"observations", rep.observations},
                    {"bytes_read", rep.bytes_read}, {"bytes_written", rep.bytes_written}};
    Status js = write_file_atomically(args.json, j.dump(2) + "\n");
    if (!js) return report_error(cmd, js.message());
  }
  return 0;
}

int run_merge(const MergeArgs& args) {
  const std::string cmd = "merge";
  char* end = nullptr;
  const double keep_gb = std::strtod(args.keep_free.c_str(), &end);
  if (args.keep_free.empty() || *end != 0 || !(keep_gb >= 0) || !std::isfinite(keep_gb))
    return report_error(cmd, "--keep-free must be a number of GB >= 0, not '" + args.keep_free + "'");
  if (merge_is_current(args)) {
    std::printf("%s is up to date (merged from these parts, as recorded in %s), skipped\n", args.out.c_str(),
                args.json.c_str());
    return 0;
  }
  MergeReport rep;
  MergeOptions options;
  options.keep_free_bytes = uint64_t(keep_gb * 1e9);
  Status s = merge_samples_parts(args.parts, args.out, options, &rep);
  if (!s) return report_error(cmd, s.message());
  std::printf("merged %zu parts into %s: atlas %ux%u, %zu valid texels (%zu unseen), %zu cameras, %zu samples, %.1f MB in %.2f s\n",
              args.parts.size(), args.out.c_str(), rep.atlas_width, rep.atlas_height, rep.texels, rep.unseen_texels,
              rep.camera_names.size(), rep.samples, rep.file_bytes / 1e6, rep.seconds);
  if (rep.exposure_equalised) {
    glm::vec3 lo(1e30f), hi(0.f);
    for (const glm::vec3& g : rep.exposure_gains) lo = glm::min(lo, g), hi = glm::max(hi, g);
    std::printf("  exposure gains (R, G, B) from %zu shared texels: min (%.3f, %.3f, %.3f), max (%.3f, %.3f, %.3f)\n",
                rep.exposure_texels, lo.x, lo.y, lo.z, hi.x, hi.y, hi.z);
  }
  if (!args.json.empty()) {
    auto stamp = stamp_file(args.out);
    if (!stamp) return report_error(cmd, stamp.message());
    json parts = json::array(), files = json::array(), fields = json::array(), gains = json::array();
    for (const auto& [p, d] : rep.origin.parts) parts.push_back({p, d});
    for (const FileStamp& f : rep.origin.files) files.push_back({f.path, f.bytes, f.mtime_ns});
    for (const auto& [k, v] : rep.origin.identity.fields) fields.push_back({k, v});
    for (size_t i = 0; i < rep.exposure_gains.size(); ++i)
      gains.push_back({{"camera", rep.camera_names[i]},
                       {"gain", {rep.exposure_gains[i].x, rep.exposure_gains[i].y, rep.exposure_gains[i].z}}});
    const json j = {
        {"step", "merge"},
        {"asset", stamp_json(*stamp)},
        {"origin", {{"bake", {{"key", rep.origin.identity.key()}, {"fields", fields}}}, {"parts", parts}, {"files", files}}},
        {"shards", args.parts.size()},
        {"cameras", rep.camera_names.size()},
        {"texels", rep.texels},
        {"unseen_texels", rep.unseen_texels},
        {"visible_samples", rep.samples},
        {"rays", rep.rays},
        {"asset_bytes", rep.file_bytes},
        {"bytes_read", rep.bytes_read},
        {"seconds", rep.seconds},
        {"exposure_gains", gains},
        {"exposure_texels", rep.exposure_texels}};
    Status js = write_file_atomically(args.json, j.dump(2) + "\n");
    if (!js) return report_error(cmd, js.message());
  }
  return 0;
}

}  // namespace

bool merged_asset_is_current(const std::string& path, const BakeIdentity& identity) {
  auto record = read_record(path);
  if (!record || !asset_unchanged(*record)) return false;
  try {
    const json& origin = (*record)["origin"];
    if (origin.at("bake").at("key").get<std::string>() != identity.key()) return false;
    for (const json& f : origin.at("files")) {
      auto now = stamp_file(f.at(0).get<std::string>());
      if (!now || now->bytes != f.at(1).get<uint64_t>() || now->mtime_ns != f.at(2).get<int64_t>()) return false;
    }
    return true;
  } catch (const json::exception&) {
    return false;
  }
}

void add_merge_command(CLI::App& app, Context& ctx) {
  auto args = std::make_shared<MergeArgs>();
  auto* cmd = app.add_subcommand(
      "merge", "join the parts of a sharded bake: its samples parts into the asset, or its exposure parts into gains");
  cmd->add_option("parts", args->parts, "every shard's part, in any order")->required();
  cmd->add_option("--out", args->out, "the asset (.mtex), or for exposure parts the gains part")->required();
  cmd->add_option("--json", args->json,
                  "also write a summary as JSON; for an asset, also what it was made from (a merge whose asset and "
                  "parts have not changed since is skipped)");
  cmd->add_option("--keep-free", args->keep_free, "GB of disk that must stay free beside the asset")->capture_default_str();
  cmd->callback([&ctx, args] {
    auto kind = part_kind(args->parts.front());
    if (!kind) {
      ctx.exit_code = report_error("merge", kind.message());
      return;
    }
    ctx.exit_code = *kind == "exposure" ? run_reduce(*args) : run_merge(*args);
  });
}

}  // namespace machtex::cli
