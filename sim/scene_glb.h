// Writes a Scene's mesh as glTF binary (.glb), one primitive per material named by its
// texture kind, for inspection in any 3D viewer. Positions are in Habitat's world frame
// (+Y up), which glTF shares, or in Matterport3D's Z-up frame, (x, -z, y) of Habitat's, as
// MP3D's scene meshes are stored (sim/mp3d_scene.h).
#pragma once

#include <filesystem>

#include "sim/scene.h"

namespace unscene {

enum class GlbFrame { y_up, z_up };

void write_glb(const Scene& scene, const std::filesystem::path& path,
               GlbFrame frame = GlbFrame::y_up);

}  // namespace unscene
