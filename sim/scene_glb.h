// Writes a Scene's mesh as glTF binary (.glb), one primitive per material, for inspection
// in any 3D viewer. Positions are in Habitat's world frame (+Y up), which glTF shares.
#pragma once

#include <filesystem>

#include "sim/scene.h"

namespace unscene {

void write_glb(const Scene& scene, const std::filesystem::path& path);

}  // namespace unscene
