#pragma once
// Helpers the Python module's translation units share beyond py_common.h: argument conversions
// and the option checks (the command-line tools' rules, with their messages).

#include <glm/glm.hpp>

#include <vector>

#include "py_common.h"
#include "runtime/asset.h"
#include "runtime/blend.h"
#include "runtime/playback.h"
#include "runtime/seams.h"

namespace machtex::py {

glm::vec3 to_vec3(const pyb::handle& obj, const char* what);
pyb::array from_vec3(const glm::vec3& v);
// A texture of another size than the asset's atlas raises.
void check_texture(const AssetView& asset, const ViewTexture& texture, const char* what);
// Takes over the candidates: (records,) CANDIDATE_DTYPE.
pyb::array candidates_array(std::vector<TmCandidate>&& candidates);
void validate(const BlendOptions& options);
void validate(const SeamOptions& options);
void validate(const TemporalOptions& options);
void validate(const PlaybackOptions& options);
BlendMode parse_mode(const std::string& text);
SeamStrategy parse_strategy(const std::string& text);
// SeamOptions from the Python keyword arguments, validated.
SeamOptions seam_options(const std::string& strategy, int t_n_cameras, float radius, float edge_threshold,
                         int cut_tile);

}  // namespace machtex::py
