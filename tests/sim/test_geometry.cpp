#include <gtest/gtest.h>

#include "sim/geometry.h"
#include "sim/map_grid.h"
#include "sim/random.h"

namespace unscene {
namespace {

TEST(Geometry, AreaContainsAndMargin) {
  const Polygon square = {{0, 0}, {2, 0}, {2, 2}, {0, 2}};
  EXPECT_DOUBLE_EQ(signed_area(square), 4.0);
  EXPECT_TRUE(contains(square, {1, 1}));
  EXPECT_FALSE(contains(square, {3, 1}));
  EXPECT_TRUE(contains_with_margin(square, {1, 1}, 0.9));
  EXPECT_FALSE(contains_with_margin(square, {0.1, 1}, 0.2));
  EXPECT_NEAR(distance_to_boundary(square, {0.5, 1.2}), 0.5, 1e-12);
}

TEST(Geometry, TriangulationCoversAnLShape) {
  const Polygon l_shape = {{0, 0}, {3, 0}, {3, 1}, {1, 1}, {1, 3}, {0, 3}};
  const auto tris = triangulate(l_shape);
  ASSERT_EQ(tris.size() % 3, 0u);
  double area = 0;
  for (size_t i = 0; i < tris.size(); i += 3)
    area += signed_area({l_shape[tris[i]], l_shape[tris[i + 1]], l_shape[tris[i + 2]]});
  EXPECT_NEAR(area, signed_area(l_shape), 1e-9);
  EXPECT_NEAR(area, 5.0, 1e-9);
}

TEST(Geometry, RemoveCollinearKeepsCorners) {
  const Polygon p = {{0, 0}, {1, 0}, {2, 0}, {2, 2}, {0, 2}, {0, 1}};
  EXPECT_EQ(remove_collinear(p).size(), 4u);
}

TEST(MapGrid, RoundTripsOverManyPoints) {
  const MapGrid grid = MapGrid::covering({{-7.3, -2.1}, {5.2, 9.9}}, 0.05, 1.0);
  Rng rng(3);
  for (int i = 0; i < 2000; ++i) {
    const Cell cell{rng.uniform_int(0, grid.rows - 1), rng.uniform_int(0, grid.cols - 1)};
    EXPECT_EQ(grid.world_to_cell(grid.cell_to_world(cell)), cell);
    const Vec2 p(rng.uniform(-8, 6), rng.uniform(-3, 10));
    const Vec2 centre = grid.cell_to_world(grid.world_to_cell(p));
    EXPECT_LE(std::abs(centre.x() - p.x()), grid.metres_per_cell / 2 + 1e-9);
    EXPECT_LE(std::abs(centre.y() - p.y()), grid.metres_per_cell / 2 + 1e-9);
  }
  // Rows run along +z, columns along +x.
  const Cell a = grid.world_to_cell(0.0, 0.0), b = grid.world_to_cell(1.0, 0.0),
             c = grid.world_to_cell(0.0, 1.0);
  EXPECT_EQ(b.row, a.row);
  EXPECT_GT(b.col, a.col);
  EXPECT_EQ(c.col, a.col);
  EXPECT_GT(c.row, a.row);
}

TEST(Rng, SameSeedSameSequence) {
  Rng a(42), b(42), c(43);
  bool differs = false;
  for (int i = 0; i < 100; ++i) {
    const uint64_t x = a.next();
    EXPECT_EQ(x, b.next());
    differs |= x != c.next();
  }
  EXPECT_TRUE(differs);
}

}  // namespace
}  // namespace unscene
