// Habitat's .navmesh files, as habitat-sim's PathFinder saves and loads them: little-endian,
// a header (int32 magic 'MSET', int32 version 1 or 2, int32 tile count, the 28 bytes of
// dtNavMeshParams), in version 2 the 56 bytes of Habitat's NavMeshSettings (13 float32 and
// 3 bools, padded), then per tile a uint32 tile reference, an int32 size and standard Detour
// tile data. Stock Detour reads the tiles; docs/scenes.md describes the layout.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "sim/navmesh.h"

namespace unscene {

constexpr int kHabitatNavMeshMagic = 'M' << 24 | 'S' << 16 | 'E' << 8 | 'T';
constexpr int kHabitatNavMeshVersion = 2;

// The file's bytes (version 2, with `settings`).
std::string habitat_navmesh_bytes(const DetourTiles& tiles, const NavMeshSettings& settings);

// Parses the bytes; `settings`, when given, receives the version-2 build settings (nullopt
// for version 1). Throws Error naming `source` for a bad magic, version, count or length.
DetourTiles parse_habitat_navmesh(const std::string& bytes, const std::string& source,
                                  std::optional<NavMeshSettings>* settings = nullptr);

// Writes `navmesh` (built with `settings`) atomically.
void save_habitat_navmesh(const NavMesh& navmesh, const NavMeshSettings& settings,
                          const std::filesystem::path& path);
// Reads a .navmesh file into a NavMesh; errors name the file.
NavMesh load_habitat_navmesh(const std::filesystem::path& path,
                             std::optional<NavMeshSettings>* settings = nullptr);

}  // namespace unscene
