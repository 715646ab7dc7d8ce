// Large photo sets (issue "Scale"): `machtex bake` over 10, 25 and 50 photographs of 24 MP
// (6000 x 4000) stored as JPEG, each bake in a child process so that its peak RSS is its own
// (wait4's rusage). Reported per count: peak RSS, disk used (photos + asset; the bake writes no
// scratch), seconds, photos and megapixels per second. Baselines in the same run: the old
// all-in-memory bake (load_photos + bake_proxy_in_memory) at the smallest count, also in a child, and
// the raw JPEG decode throughput of the same files (read_image_linear, all cores).
//
// Scene: the built-in façade's plane proxy (12 m x 8 m) and its street-level arc of capture
// cameras (bake/synth/capture.h, the flat scene), photographs rendered analytically from a brick wall
// with windows (sharp edges everywhere, so the split's edge regions cover most of every photo)
// under a per-photo exposure gain of 0.85..1.15 (the exposure pass has work to do). The atlas is
// kept at 1 cm per texel (1200 x 800 texels), so the asset (about 10 bytes per sample, a sample
// per texel and camera) does not dominate memory. Generation is not measured.
//
//   scale_bench [--scale_dir=DIR] [--scale_counts=10,25,50] [--scale_size=6000x4000]
//               [--scale_shards=1,2,5,10] [--scale_keep] [benchmark flags]
// --scale_shards adds BM_ShardedBake: the largest count baked in that many shards, step by step,
// against BM_StreamedBake's unsharded bake of it.
// DIR defaults to the build tree's scale_bench_data/; it is removed at the end unless
// --scale_keep. Free space is checked before anything is written.

#include <benchmark/benchmark.h>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <tbb/parallel_for.h>
#include <OpenImageIO/imageio.h>

#include <fcntl.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <malloc.h>
#include <numeric>
#include <sstream>
#include <string>
#include <vector>

#include "bake/photos.h"
#include "bake/pipeline.h"
#include "bake/synth/capture.h"
#include "geometry/facade.h"
#include "geometry/obj_io.h"
#include "runtime/asset.h"
#include "runtime/io/camera_json.h"
#include "runtime/io/image_io.h"
#include "runtime/timing.h"

namespace fs = std::filesystem;

namespace machtex {
namespace {

struct Config {
  std::string dir = std::string(MACHTEX_BINARY_DIR) + "/scale_bench_data";
  std::vector<int> counts = {10, 25, 50};
  int width = 6000, height = 4000;
  bool keep = false;
  std::vector<int> shards;  // --scale_shards: sharded bakes of the largest count (BM_ShardedBake)
  std::string self;
};
Config& config() {
  static Config c;
  return c;
}


// The painted wall at (x, z) metres: bricks with mortar, windows with frames, in linear light.
glm::vec3 wall(double x, double z) {
  const double wx = std::fmod(x + 6.0 + 300.0, 3.0), wz = z - 1.2;
  const int floor = int(std::floor(wz / 2.6));
  const double fz = wz - 2.6 * floor;
  if (floor >= 0 && floor < 3 && wx > 0.9 && wx < 2.1 && fz < 1.6) {
    if (wx < 0.98 || wx > 2.02 || fz < 0.08 || fz > 1.52 || std::fabs(wx - 1.5) < 0.03 || std::fabs(fz - 0.8) < 0.03)
      return glm::vec3(0.85f, 0.85f, 0.8f);  // frame and glazing bars
    return glm::vec3(0.04f, 0.05f, 0.07f);   // glass
  }
  const double row = std::floor(z / 0.08);
  const double bx = x + (int(row) % 2 ? 0.12 : 0.0);
  const double col = std::floor(bx / 0.24);
  if (z - row * 0.08 < 0.012 || bx - col * 0.24 < 0.012) return glm::vec3(0.6f, 0.58f, 0.55f);  // mortar
  uint32_t h = uint32_t(int64_t(col) * 73856093) ^ uint32_t(int64_t(row) * 19349663);
  h = (h ^ (h >> 13)) * 1274126177u;
  const float t = float(h >> 8) / float(1 << 24);
  return glm::vec3(0.35f + 0.25f * t, 0.15f + 0.1f * t, 0.08f + 0.05f * t);
}

Status write_jpeg(const std::string& path, const std::vector<uint8_t>& srgb, int w, int h) {
  auto out = OIIO::ImageOutput::create(path);
  if (!out) return Status::error(path + ": cannot create");
  OIIO::ImageSpec spec(w, h, 3, OIIO::TypeDesc::UINT8);
  spec.attribute("Compression", "jpeg:92");
  if (!out->open(path, spec) || !out->write_image(OIIO::TypeDesc::UINT8, srgb.data()) || !out->close())
    return Status::error(path + ": " + out->geterror());
  return Status::ok();
}

uint64_t folder_free(const std::string& dir) {
  std::error_code ec;
  fs::path p(dir);
  while (!p.empty() && !fs::exists(p, ec)) p = p.parent_path();
  const auto space = fs::space(p.empty() ? fs::path(".") : p, ec);
  return ec ? 0 : space.available;
}

uint64_t file_size(const std::string& path) {
  std::error_code ec;
  const auto n = fs::file_size(path, ec);
  return ec ? 0 : n;
}

constexpr float kTexelSize = 0.01f;  // metres: 1200 x 800 texels on the 12 m x 8 m wall

struct Data {
  Status status = Status::ok();
  std::string proxy;
  std::vector<Camera> cameras;  // all of them, absolute image paths
  std::vector<uint64_t> photo_bytes;
  double generate_seconds = 0;
  std::string cameras_for(int n) const { return config().dir + "/cameras_" + std::to_string(n) + ".json"; }
  std::vector<size_t> subset(int n) const {  // every (max / n)-th camera: each count spans the arc
    std::vector<size_t> pick;
    for (int i = 0; i < n; ++i) pick.push_back(size_t(int64_t(i) * int64_t(cameras.size()) / n));
    return pick;
  }
  uint64_t bytes_of(int n) const {
    uint64_t b = 0;
    for (size_t i : subset(n)) b += photo_bytes[i];
    return b;
  }
};

Data generate() {
  Data d;
  const Config& cfg = config();
  const int max = *std::max_element(cfg.counts.begin(), cfg.counts.end());
  // JPEG at quality 92 of this wall is about 0.5 byte per pixel, the largest asset about 10 bytes
  // per texel and camera; the estimate doubles both.
  const double pixels = double(cfg.width) * cfg.height;
  const uint64_t needed = uint64_t(2.0 * (max * pixels * 0.5 + 1200.0 * 800.0 * max * 10.0));
  const uint64_t available = folder_free(cfg.dir);
  if (available < needed) {
    char buf[512];
    std::snprintf(buf, sizeof buf, "needs about %.3g GB in %s, only %.3g GB free", double(needed) / 1e9,
                  cfg.dir.c_str(), double(available) / 1e9);
    d.status = Status::error(buf);
    return d;
  }
  std::error_code ec;
  fs::create_directories(cfg.dir + "/photos", ec);
  const ProceduralScene scene = build_scene(SceneKind::flat);
  Mesh plane;
  plane.positions = {{-6, 0, 8}, {6, 0, 8}, {6, 0, 0}, {-6, 0, 0}};
  plane.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  plane.indices = {0, 3, 2, 0, 2, 1};
  d.proxy = cfg.dir + "/proxy.obj";
  if (Status s = write_obj(d.proxy, plane); !s) return d.status = s, d;
  d.cameras = capture_photo_cameras(scene, max, cfg.width, cfg.height);
  const auto t0 = Clock::now();
  std::vector<uint8_t> srgb(size_t(cfg.width) * cfg.height * 3);
  float to_code[4097];
  for (int i = 0; i <= 4096; ++i) to_code[i] = linear_to_srgb(float(i) / 4096.f) * 255.f + 0.5f;
  for (size_t i = 0; i < d.cameras.size(); ++i) {
    Camera& c = d.cameras[i];
    c.image = cfg.dir + "/photos/" + c.name + ".jpg";
    const float gain = 0.85f + 0.3f * float(std::fmod(0.618034 * double(i), 1.0));
    const glm::dvec3 eye = c.center();
    tbb::parallel_for(0, cfg.height, [&](int y) {
      for (int x = 0; x < cfg.width; ++x) {
        const glm::dvec3 dir = c.pixel_ray({x + 0.5, y + 0.5});
        glm::vec3 v(0.55f, 0.65f, 0.8f);  // sky
        if (dir.y > 1e-9) {
          const glm::dvec3 p = eye + (-eye.y / dir.y) * dir;
          if (p.x >= -6 && p.x <= 6 && p.z >= 0 && p.z <= 8) v = wall(p.x, p.z);
          else if (p.z < 0) v = glm::vec3(0.2f);
        } else if (dir.z < 0) {
          v = glm::vec3(0.2f);  // street
        }
        v = glm::clamp(v * gain, 0.f, 1.f);
        uint8_t* o = &srgb[(size_t(y) * cfg.width + x) * 3];
        for (int k = 0; k < 3; ++k) o[k] = uint8_t(to_code[int(v[k] * 4096.f)]);
      }
    });
    if (Status s = write_jpeg(c.image, srgb, cfg.width, cfg.height); !s) return d.status = s, d;
    d.photo_bytes.push_back(file_size(c.image));
  }
  for (int n : cfg.counts) {
    std::vector<Camera> cams;
    for (size_t i : d.subset(n)) cams.push_back(d.cameras[i]);
    if (Status s = write_camera_json(d.cameras_for(n), cams); !s) return d.status = s, d;
  }
  d.generate_seconds = seconds_since(t0);
  uint64_t total = 0;
  for (uint64_t b : d.photo_bytes) total += b;
  std::printf("generated %d photos %dx%d as JPEG in %.0f s, %.1f MB each on average, in %s\n", max, cfg.width,
              cfg.height, d.generate_seconds, double(total) / 1e6 / max, cfg.dir.c_str());
  return d;
}

Data& data() {
  static Data d = generate();
  return d;
}

struct Child {
  int exit_code = -1;
  double seconds = 0;
  double cpu_seconds = 0;  // user + system
  double peak_rss_mb = 0;
  std::string log;
};

// Runs argv as a child process (stdout and stderr to `log`), its own peak RSS from wait4.
Child run_child(const std::vector<std::string>& argv, const std::string& log) {
  Child r;
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const auto t0 = Clock::now();
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, 1);
      dup2(fd, 2);
    }
    execv(args[0], args.data());
    _exit(127);
  }
  int status = 0;
  rusage ru{};
  wait4(pid, &status, 0, &ru);
  r.seconds = seconds_since(t0);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.peak_rss_mb = double(ru.ru_maxrss) / 1024.0;  // kilobytes on Linux
  r.cpu_seconds = double(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) + 1e-6 * double(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  r.log = ss.str();
  return r;
}

double json_number(const std::string& text, const std::string& key) {
  const size_t at = text.find("\"" + key + "\":");
  return at == std::string::npos ? -1.0 : std::atof(text.c_str() + at + key.size() + 3);
}

struct Row {
  std::string what;
  int photos = 0;
  double peak_rss_mb = 0, disk_mb = 0, asset_mb = 0, seconds = 0, mp_per_s = 0, split_s = -1, sampling_s = -1;
};
std::vector<Row>& rows() {
  static std::vector<Row> r;
  return r;
}

void report(benchmark::State& state, const Row& row) {
  state.counters["peak_rss_MB"] = row.peak_rss_mb;
  state.counters["disk_MB"] = row.disk_mb;
  state.counters["asset_MB"] = row.asset_mb;
  state.counters["seconds"] = row.seconds;
  state.counters["photos_per_s"] = row.photos / row.seconds;
  state.counters["MP_per_s"] = row.mp_per_s;
  rows().push_back(row);
}

// A bake's row: its child's peak RSS and time, the asset it wrote, the disk its photos and asset use.
Row bake_row(const char* what, int n, const Child& c, const std::string& asset) {
  Row row;
  row.what = what;
  row.photos = n;
  row.peak_rss_mb = c.peak_rss_mb;
  row.asset_mb = double(file_size(asset)) / 1e6;
  row.disk_mb = double(data().bytes_of(n)) / 1e6 + row.asset_mb;
  row.seconds = c.seconds;
  row.mp_per_s = double(n) * config().width * config().height / 1e6 / c.seconds;
  return row;
}

// The unsharded bake of the largest count, kept for BM_ShardedBake.
struct Unsharded {
  double seconds = 0, cpu_seconds = 0, peak_rss_mb = 0;
  std::string asset;
};
Unsharded& unsharded() {
  static Unsharded u;
  return u;
}

bool same_file(const std::string& a, const std::string& b) {
  std::ifstream x(a, std::ios::binary), y(b, std::ios::binary);
  if (!x || !y || file_size(a) != file_size(b)) return false;
  std::vector<char> bx(1 << 20), by(1 << 20);
  while (x && y) {
    x.read(bx.data(), std::streamsize(bx.size()));
    y.read(by.data(), std::streamsize(by.size()));
    if (x.gcount() != y.gcount() || std::memcmp(bx.data(), by.data(), size_t(x.gcount())) != 0) return false;
  }
  return true;
}

void BM_StreamedBake(benchmark::State& state) {
  const Data& d = data();
  if (!d.status) return state.SkipWithError(d.status.message().c_str());
  const int n = int(state.range(0));
  const std::string out = config().dir + "/asset_" + std::to_string(n) + ".mtex";
  const std::string json = config().dir + "/bake_" + std::to_string(n) + ".json";
  Child c;
  for (auto _ : state) {
    c = run_child({MACHTEX_TOOL, "bake", "--proxy", d.proxy, "--cameras", d.cameras_for(n), "--out", out,
                   "--texel-size", std::to_string(kTexelSize), "--json", json},
                  config().dir + "/bake_" + std::to_string(n) + ".log");
    state.SetIterationTime(c.seconds);
  }
  if (c.exit_code != 0) return state.SkipWithError(("machtex bake failed: " + c.log).c_str());
  std::ifstream in(json);
  std::stringstream ss;
  ss << in.rdbuf();
  Row row = bake_row("machtex bake (streamed)", n, c, out);
  row.split_s = json_number(ss.str(), "split_seconds");
  row.sampling_s = json_number(ss.str(), "sampling_seconds");
  // The same file as the in-memory bake's, when that ran at this count.
  const std::string reference = config().dir + "/in_memory_" + std::to_string(n) + ".mtex";
  std::error_code ec;
  if (fs::exists(reference, ec)) {
    std::ifstream x(out, std::ios::binary), y(reference, std::ios::binary);
    std::vector<char> bx(1 << 20), by(1 << 20);
    bool same = file_size(out) == file_size(reference);
    while (same && x && y) {
      x.read(bx.data(), std::streamsize(bx.size()));
      y.read(by.data(), std::streamsize(by.size()));
      same = x.gcount() == y.gcount() && std::memcmp(bx.data(), by.data(), size_t(x.gcount())) == 0;
    }
    state.counters["same_as_in_memory"] = same ? 1 : 0;
    std::printf("%d photos: the streamed asset is %s the in-memory one\n", n, same ? "byte for byte" : "NOT");
    fs::remove(reference, ec);
  }
  report(state, row);
  if (!config().shards.empty() && n == *std::max_element(config().counts.begin(), config().counts.end())) {
    unsharded() = {c.seconds, c.cpu_seconds, c.peak_rss_mb, out};  // the baseline of BM_ShardedBake
    return;
  }
  fs::remove(out, ec);
}

// The old path: every photo decoded and split in memory (load_photos + bake_proxy_in_memory), in a child.
void BM_InMemoryBake(benchmark::State& state) {
  const Data& d = data();
  if (!d.status) return state.SkipWithError(d.status.message().c_str());
  const int n = int(state.range(0));
  // About 36 bytes per pixel of every photo plus the split's temporaries: skip what cannot fit.
  const double need_gb = double(n) * config().width * config().height * 40.0 / 1e9 + 2.0;
  const double have_gb = double(sysconf(_SC_AVPHYS_PAGES)) * double(sysconf(_SC_PAGESIZE)) / 1e9;
  if (need_gb > have_gb) return state.SkipWithError("not enough free memory for the in-memory bake");
  const std::string out = config().dir + "/in_memory_" + std::to_string(n) + ".mtex";
  Child c;
  for (auto _ : state) {
    c = run_child({config().self, "--scale_child_in_memory=" + d.cameras_for(n) + "," + d.proxy + "," + out},
                  config().dir + "/in_memory_" + std::to_string(n) + ".log");
    state.SetIterationTime(c.seconds);
  }
  if (c.exit_code != 0) return state.SkipWithError(("in-memory bake failed: " + c.log).c_str());
  report(state, bake_row("in-memory bake (baseline)", n, c, out));  // its asset stays for BM_StreamedBake to compare with
}

// Raw JPEG decoding of the same files to linear RGB (read_image_linear), photos in parallel.
void BM_JpegDecode(benchmark::State& state) {
  const Data& d = data();
  if (!d.status) return state.SkipWithError(d.status.message().c_str());
  const int n = int(state.range(0));
  const std::vector<size_t> pick = d.subset(n);
  double seconds = 0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    tbb::parallel_for(size_t(0), pick.size(), [&](size_t i) {
      auto img = read_image_linear(d.cameras[pick[i]].image, 3);
      benchmark::DoNotOptimize(img);
    });
    seconds = seconds_since(t0);
    state.SetIterationTime(seconds);
  }
  Row row;
  row.what = "JPEG decode (baseline)";
  row.photos = n;
  row.seconds = seconds;
  row.disk_mb = double(d.bytes_of(n)) / 1e6;
  row.mp_per_s = double(n) * config().width * config().height / 1e6 / seconds;
  report(state, row);
}

// A sharded bake of the largest count on this machine, one step after another, each a child
// process (what one node of a cluster runs): the commands `machtex cluster slurm --emit-commands`
// writes, each step's wall time, CPU time and peak RSS, and the bytes it read and wrote from its
// --json. Baseline in the same run: the unsharded bake of BM_StreamedBake, which the merged asset
// must equal byte for byte. Shards run in turn here, so a cluster's wall time is the atlas, the
// slowest shard of each pass, the reduce and the merge.
struct StepRun {
  std::string step;  // atlas, exposure, reduce, samples, merge
  int shard = 0;     // 1-based, 0 for the steps that are not sharded
  Child child;
  double bytes_read = 0, bytes_written = 0;
};

std::vector<std::string> split_words(const std::string& line) {
  std::vector<std::string> words;
  std::stringstream ss(line);
  for (std::string w; ss >> w;) words.push_back(w);
  return words;
}

void BM_ShardedBake(benchmark::State& state) {
  const Data& d = data();
  if (!d.status) return state.SkipWithError(d.status.message().c_str());
  const Unsharded base = unsharded();
  if (base.asset.empty()) return state.SkipWithError("the unsharded bake (BM_StreamedBake) did not run");
  const int n = *std::max_element(config().counts.begin(), config().counts.end());
  const int shards = int(state.range(0));
  const std::string tag = "sharded_" + std::to_string(shards);
  const std::string out = config().dir + "/" + tag + ".mtex", work = config().dir + "/" + tag + ".parts";
  const std::string script = config().dir + "/" + tag + ".sh";
  Child emit = run_child({MACHTEX_TOOL, "cluster", "slurm", "--shards", std::to_string(shards), "--emit-commands",
                          script, "--work", work, "--keep-parts", "--", "--proxy", d.proxy, "--cameras",
                          d.cameras_for(n), "--texel-size", std::to_string(kTexelSize), "--out", out},
                         config().dir + "/" + tag + "_emit.log");
  if (emit.exit_code != 0) return state.SkipWithError(("--emit-commands failed: " + emit.log).c_str());
  std::error_code ec;
  fs::create_directories(work, ec);
  std::vector<StepRun> runs;
  for (auto _ : state) {
    std::ifstream in(script);
    int counter = 0;
    for (std::string line; std::getline(in, line);) {
      if (line.empty() || line[0] == '#' || line.rfind(MACHTEX_TOOL, 0) != 0) continue;  // set, cd, mkdir, rm
      std::vector<std::string> argv = split_words(line);
      StepRun r;
      const bool merge = argv[1] == "merge";
      const auto has = [&](const char* w) { return std::find(argv.begin(), argv.end(), w) != argv.end(); };
      r.step = has("--atlas-only") ? "atlas" : has("--exposure-stats") ? "exposure" : !merge ? "samples"
               : line.find(".mtex") == std::string::npos ? "reduce" : "merge";
      const auto shard = std::find(argv.begin(), argv.end(), "--shard");
      if (shard != argv.end()) r.shard = std::atoi(std::next(shard)->c_str());
      std::string json = work + "/" + std::to_string(counter++) + "-" + r.step + ".json";
      const auto given = std::find(argv.begin(), argv.end(), "--json");
      if (given != argv.end()) json = *std::next(given);
      else argv.insert(argv.end(), {"--json", json});
      r.child = run_child(argv, work + "/" + std::to_string(counter) + "-" + r.step + ".log");
      if (r.child.exit_code != 0) return state.SkipWithError((line + ": " + r.child.log).c_str());
      std::ifstream j(json);
      std::stringstream ss;
      ss << j.rdbuf();
      r.bytes_read = json_number(ss.str(), "bytes_read");
      r.bytes_written = r.step == "merge" ? json_number(ss.str(), "asset_bytes") : json_number(ss.str(), "bytes_written");
      runs.push_back(r);
    }
    double wall = 0;
    for (const StepRun& r : runs) wall += r.child.seconds;
    state.SetIterationTime(wall);
  }
  const bool same = same_file(out, base.asset);
  // Per shard: its exposure and samples steps together; per step kind: sums and extremes.
  std::vector<double> shard_wall(size_t(shards), 0.0), shard_cpu(size_t(shards), 0.0), shard_rss(size_t(shards), 0.0);
  double cpu = 0, atlas_s = 0, reduce_s = 0, merge_s = 0;
  struct Io {
    double read = 0, written = 0;
    int count = 0;
  };
  std::vector<std::pair<std::string, Io>> io;
  for (const StepRun& r : runs) {
    cpu += r.child.cpu_seconds;
    if (r.shard > 0) {
      shard_wall[size_t(r.shard - 1)] += r.child.seconds;
      shard_cpu[size_t(r.shard - 1)] += r.child.cpu_seconds;
      shard_rss[size_t(r.shard - 1)] = std::max(shard_rss[size_t(r.shard - 1)], r.child.peak_rss_mb);
    }
    if (r.step == "atlas") atlas_s = r.child.seconds;
    if (r.step == "reduce") reduce_s = r.child.seconds;
    if (r.step == "merge") merge_s = r.child.seconds;
    auto it = std::find_if(io.begin(), io.end(), [&](const auto& p) { return p.first == r.step; });
    if (it == io.end()) it = io.insert(io.end(), {r.step, Io{}});
    it->second.read += r.bytes_read;
    it->second.written += r.bytes_written;
    ++it->second.count;
  }
  const double mean = std::accumulate(shard_wall.begin(), shard_wall.end(), 0.0) / shards;
  const double slowest = *std::max_element(shard_wall.begin(), shard_wall.end());
  const double fastest = *std::min_element(shard_wall.begin(), shard_wall.end());
  const double peak = *std::max_element(shard_rss.begin(), shard_rss.end());
  state.counters["same_as_unsharded"] = same ? 1 : 0;
  state.counters["shard_wall_max_s"] = slowest;
  state.counters["balance_pct"] = 100.0 * std::max(slowest - mean, mean - fastest) / mean;
  state.counters["cpu_vs_unsharded"] = cpu / base.cpu_seconds;
  state.counters["merge_vs_unsharded"] = merge_s / base.seconds;
  state.counters["shard_rss_vs_unsharded"] = peak / base.peak_rss_mb;
  std::printf("\n%d shards of %d photos: merged asset %s the unsharded bake's\n", shards, n,
              same ? "is byte for byte" : "DIFFERS FROM");
  std::printf("  unsharded (same run): %.1f s wall, %.1f s CPU, %.0f MB peak RSS\n", base.seconds, base.cpu_seconds,
              base.peak_rss_mb);
  std::printf("  | shard | photos | wall s | CPU s | peak RSS MB |\n  |---|---|---|---|---|\n");
  for (int i = 0; i < shards; ++i) {
    int photos = 0;
    for (const StepRun& r : runs)
      if (r.shard == i + 1 && r.step == "samples") {
        const size_t at = r.child.log.find("samples of ");
        photos = at == std::string::npos ? 0 : std::atoi(r.child.log.c_str() + at + 11);
      }
    std::printf("  | %d | %d | %.1f | %.1f | %.0f |\n", i + 1, photos, shard_wall[size_t(i)], shard_cpu[size_t(i)],
                shard_rss[size_t(i)]);
  }
  std::printf("  shard wall: mean %.1f s, slowest %.1f s, fastest %.1f s: balance within %.1f%%\n", mean, slowest,
              fastest, 100.0 * std::max(slowest - mean, mean - fastest) / mean);
  std::printf("  atlas %.2f s, reduce %.2f s, merge %.2f s (%.1f%% of the unsharded bake)\n", atlas_s, reduce_s,
              merge_s, 100.0 * merge_s / base.seconds);
  std::printf("  CPU over every step %.1f s = %.3f x the unsharded bake's; shard peak RSS %.0f MB = %.2f x\n", cpu,
              cpu / base.cpu_seconds, peak, peak / base.peak_rss_mb);
  std::printf("  cluster wall (atlas + slowest shard of each pass + reduce + merge) %.1f s\n",
              [&] {
                double w = atlas_s + reduce_s + merge_s;
                for (const char* pass : {"exposure", "samples"}) {
                  double m = 0;
                  for (const StepRun& r : runs)
                    if (r.step == pass) m = std::max(m, r.child.seconds);
                  w += m;
                }
                return w;
              }());
  std::printf("  | step | runs | MB read | MB written |\n  |---|---|---|---|\n");
  for (const auto& [step, v] : io)
    std::printf("  | %s | %d | %.1f | %.1f |\n", step.c_str(), v.count, v.read / 1e6, v.written / 1e6);
  fs::remove_all(work, ec);
  fs::remove(out, ec);
  fs::remove(script, ec);
}

// The child of BM_InMemoryBake: CAMERAS,PROXY,OUT.
int in_memory_child(const std::string& arg) {
  const size_t a = arg.find(','), b = arg.find(',', a + 1);
  const std::string cameras_path = arg.substr(0, a), proxy_path = arg.substr(a + 1, b - a - 1), out = arg.substr(b + 1);
  auto cameras = read_camera_json(cameras_path);
  auto proxy = read_obj(proxy_path);
  if (!cameras || !proxy) return std::fprintf(stderr, "cannot read the inputs\n"), 1;
  auto photos = load_photos(cameras->cameras);
  if (!photos) return std::fprintf(stderr, "%s\n", photos.message().c_str()), 1;
  PipelineOptions o;
  o.texel_size = kTexelSize;
  PipelineReport rep;
  auto asset = bake_proxy_in_memory(*proxy, cameras->cameras, *photos, o, {}, &rep);
  if (!asset) return std::fprintf(stderr, "%s\n", asset.message().c_str()), 1;
  if (Status s = write_asset(out, *asset); !s) return std::fprintf(stderr, "%s\n", s.message().c_str()), 1;
  std::printf("split %.2f s, sampling %.2f s, total %.2f s\n", rep.stats.split_seconds, rep.stats.sampling_seconds,
              rep.total_seconds);
  return 0;
}

}  // namespace
}  // namespace machtex

int main(int argc, char** argv) {
  using namespace machtex;
  // As the machtex tool does (bake/main.cpp): keep freed memory instead of paying fresh page
  // faults for every large buffer.
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  Config& cfg = config();
  cfg.self = fs::canonical("/proc/self/exe").string();
  std::vector<char*> rest;
  for (int i = 0; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char* key) { return a.rfind(key, 0) == 0 ? a.substr(std::strlen(key)) : std::string(); };
    if (a.rfind("--scale_child_in_memory=", 0) == 0) return in_memory_child(value("--scale_child_in_memory="));
    if (a.rfind("--scale_dir=", 0) == 0) cfg.dir = value("--scale_dir=");
    else if (a.rfind("--scale_counts=", 0) == 0) {
      cfg.counts.clear();
      std::stringstream ss(value("--scale_counts="));
      for (std::string n; std::getline(ss, n, ',');) cfg.counts.push_back(std::max(1, std::atoi(n.c_str())));
    } else if (a.rfind("--scale_size=", 0) == 0) {
      if (!parse_image_size(value("--scale_size="), &cfg.width, &cfg.height)) return 2;
    } else if (a.rfind("--scale_shards=", 0) == 0) {
      std::stringstream ss(value("--scale_shards="));
      for (std::string n; std::getline(ss, n, ',');) cfg.shards.push_back(std::max(1, std::atoi(n.c_str())));
    } else if (a == "--scale_keep") cfg.keep = true;
    else rest.push_back(argv[i]);
  }
  int rest_count = int(rest.size());
  benchmark::Initialize(&rest_count, rest.data());
  const int smallest = *std::min_element(cfg.counts.begin(), cfg.counts.end());
  benchmark::RegisterBenchmark("BM_JpegDecode", BM_JpegDecode)->Arg(smallest)->Iterations(1)->UseManualTime()->Unit(benchmark::kSecond);
  benchmark::RegisterBenchmark("BM_InMemoryBake", BM_InMemoryBake)->Arg(smallest)->Iterations(1)->UseManualTime()->Unit(benchmark::kSecond);
  for (int n : cfg.counts)
    benchmark::RegisterBenchmark("BM_StreamedBake", BM_StreamedBake)->Arg(n)->Iterations(1)->UseManualTime()->Unit(benchmark::kSecond);
  for (int shards : cfg.shards)
    benchmark::RegisterBenchmark("BM_ShardedBake", BM_ShardedBake)->Arg(shards)->Iterations(1)->UseManualTime()->Unit(benchmark::kSecond);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();

  std::printf("\n| run | photos | peak RSS (MB) | disk (MB) | asset (MB) | seconds | MP/s | split s | sampling s |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  for (const Row& r : rows())
    std::printf("| %s | %d | %.0f | %.0f | %.0f | %.1f | %.1f | %s | %s |\n", r.what.c_str(), r.photos, r.peak_rss_mb,
                r.disk_mb, r.asset_mb, r.seconds, r.mp_per_s,
                r.split_s >= 0 ? std::to_string(r.split_s).substr(0, 6).c_str() : "-",
                r.sampling_s >= 0 ? std::to_string(r.sampling_s).substr(0, 6).c_str() : "-");
  if (!cfg.keep) {
    std::error_code ec;
    fs::remove_all(cfg.dir, ec);
  }
  return 0;
}
