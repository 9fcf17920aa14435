// Pictures of what the sensors and maps hold, for `unscene snapshot` and later the frame
// composer: RGB and depth frames, the top-down map with the agent, the ego crops.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "render/camera.h"
#include "sim/topdown.h"

namespace unscene {

struct Image {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> rgb;  // rows from the top, 3 bytes a pixel
};

// The PNG bytes of an image.
std::string encode_png(const Image& image);
// Writes a PNG atomically; throws Error naming the path.
void write_png(const Image& image, const std::filesystem::path& path);

Image rgb_image(const Frame& frame);
// Depth as grey levels: black at the camera, white at max depth (and where nothing was hit).
Image depth_image(const Frame& frame);

// The whole house from above (-Z up): rooms tinted by type, obstacles dark, the agent as an
// arrow with its field of view, `seen` (if given) leaves unseen cells darkened by half.
Image topdown_image(const TopDownMaps& maps, const Pose& pose,
                    const std::vector<uint8_t>* seen = nullptr, int pixels_per_cell = 2);

// One crop of a 3-class map, a pixel a cell: near-white outside the house, grey inside it,
// the colour of `type` in rooms of that type (the frame's and figures' crop colours).
Image crop_image(const std::vector<uint8_t>& crop, int cells, RoomType type);

// The five ego crops side by side with their type names: white outside the house, grey
// inside it, the type's colour in rooms of that type; the agent at the centre, facing up.
Image crops_image(const std::array<std::vector<uint8_t>, kNumTargetTypes>& crops, int cells,
                  int scale = 3);

}  // namespace unscene
