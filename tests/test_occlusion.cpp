// The conservative occlusion analysis: convex rooms have no possibly blocked pairs, the
// Cornell box's blocks and the shadow plates' blocker make some.
#include <gtest/gtest.h>

#include "core/occlusion.h"
#include "scene/scene_loader.h"
#include "scene_builders.h"

namespace rad {
namespace {

OcclusionSummary analyse(const Scene& scene, const std::string& mesher) {
    auto driver = test::makeDriver(scene, mesher, "exact", "southwell");
    return analyseOcclusion(driver->mesh());
}

Scene shipped(const std::string& name) {
    return loadScene(std::string(RAD_SOURCE_DIR) + "/scenes/" + name + "/" + name + ".json");
}

TEST(Occlusion, ConvexRoomsHaveNoBlockedPairs) {
    const auto cube = analyse(test::boxRoom(0.5, 1.0, 0.0), "uniform:max_edge=0.5");
    EXPECT_EQ(cube.facing_pairs, 24u * 20u);  // 24 elements, each faces the 20 not on its own face
    EXPECT_EQ(cube.possibly_blocked, 0u);
    // The measured Cornell box is nearly convex: its red wall is 3.2 mm out of plane.
    EXPECT_EQ(analyse(shipped("cornell_box_empty"), "none").possibly_blocked, 0u);
    EXPECT_EQ(analyse(shipped("parallel_squares"), "none").possibly_blocked, 0u);
}

TEST(Occlusion, BlockersAreFound) {
    EXPECT_GT(analyse(shipped("cornell_box"), "none").possibly_blocked, 0u);
    const auto plates = analyse(shipped("shadow_plates"), "none");
    EXPECT_GT(plates.possibly_blocked, 0u);
    // Emitter -> receiver and back: the blocker lies between them.
    EXPECT_GE(plates.possibly_blocked, 2u);
}

}  // namespace
}  // namespace rad
