// The pixel contract: what an image shows (its mode) and where asperity's render keeps each
// quantity (its channels). asperity's tracer, the POV-Ray and Blender exports, the
// comparisons and the harness all speak it; nothing else spells it.
//
//   shaded  R G B lit by the scene's light, A = coverage
//   normal  R G B = n·½ + ½ (world space), A = coverage
//   depth   the ray distance t from the eye
//   volume  R G B the scene's medium lit by its light (render/volume.h), A = 1 − transmittance
//   evals   asperity only: field evaluations per pixel
//   status  asperity only: 0 miss, 1 hit, 2 step cap
#pragma once

#include <span>
#include <string>
#include <vector>

namespace asperity {

enum class Mode { Shaded, Normal, Depth, Evals, Status, Volume };

// The modes every renderer can produce and the harness compares.
inline constexpr Mode kComparedModes[] = {Mode::Shaded, Mode::Normal, Mode::Depth};
inline constexpr Mode kAllModes[] = {Mode::Shaded, Mode::Normal, Mode::Depth, Mode::Evals,
                                     Mode::Status};
// What the POV-Ray export writes and the harness can compare: the surface's modes, and the
// scene's medium (for scenes with a [volume]).
inline constexpr Mode kPovModes[] = {Mode::Shaded, Mode::Normal, Mode::Depth, Mode::Volume};
inline constexpr Mode kHarnessModes[] = {Mode::Shaded, Mode::Normal, Mode::Depth, Mode::Volume};

const char* mode_name(Mode mode);
// One of `allowed` by its name; throws std::invalid_argument("unknown <what> 'x' (a, b or c)").
Mode parse_mode(const std::string& name, std::span<const Mode> allowed = kComparedModes,
                const char* what = "mode");

// asperity's render: every quantity in one image, in this channel order.
namespace render_channel {
enum : int { R, G, B, A, NX, NY, NZ, Z, Evals, Status, Count };
}
// "R", "G", "B", "A", "N.X", "N.Y", "N.Z", "Z", "evals", "status"
const std::vector<std::string>& render_channel_names();

}  // namespace asperity
