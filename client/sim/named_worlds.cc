// The catalogue behind MakeWorld() (declared in world.h).
//
// Walls are split into pieces of at most ~4 m, each with its own texture, so
// no texture tile (6 m) repeats along a wall and every stretch of corridor is
// distinguishable -- except where "aliased" repeats ids on purpose.

#include <cmath>
#include <functional>
#include <utility>

#include "absl/strings/str_cat.h"
#include "base/status_macros.h"
#include "client/sim/world.h"

namespace loopmap::sim {
namespace {

constexpr double kMaxPieceM = 4.0;
constexpr double kCornerRadiusM = 1.0;

// Adds a->b as n equal pieces no longer than max_piece_m; piece i gets
// texture id ids(i).
absl::Status AddSplitWall(World& world, Point2 a, Point2 b, double max_piece_m,
                          const std::function<int(int)>& ids) {
  const double length = std::hypot(b.x - a.x, b.y - a.y);
  const int n = std::max(1, static_cast<int>(std::ceil(length / max_piece_m - 1e-9)));
  for (int i = 0; i < n; ++i) {
    const double t0 = static_cast<double>(i) / n, t1 = static_cast<double>(i + 1) / n;
    LM_RETURN_IF_ERROR(world.AddWall({a.x + t0 * (b.x - a.x), a.y + t0 * (b.y - a.y)},
                                     {a.x + t1 * (b.x - a.x), a.y + t1 * (b.y - a.y)}, ids(i)));
  }
  return absl::OkStatus();
}

// Counter-clockwise rectangle [x0, x1] x [y0, y1] with fresh texture ids.
absl::Status AddBox(World& world, double x0, double y0, double x1, double y1, int& next_id) {
  const Point2 corners[4] = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
  for (int k = 0; k < 4; ++k) {
    LM_RETURN_IF_ERROR(AddSplitWall(world, corners[k], corners[(k + 1) % 4], kMaxPieceM,
                                    [&](int) { return next_id++; }));
  }
  return absl::OkStatus();
}

// Outer ring 16 x 12 m; corridors 3 m wide with centre lines x = -6.5, 0, 6.5
// and y = 0, 9; two 3.5 x 6 m blocks.
absl::StatusOr<World> MakeLoopWorld() {
  World world("loop");
  int next_id = 1;
  LM_RETURN_IF_ERROR(AddBox(world, -8.0, -1.5, 8.0, 10.5, next_id));
  LM_RETURN_IF_ERROR(AddBox(world, -5.0, 1.5, -1.5, 7.5, next_id));
  LM_RETURN_IF_ERROR(AddBox(world, 1.5, 1.5, 5.0, 7.5, next_id));
  world.SetRoute(
      {
          // Round the right block first (31 m back to the start), so the first
          // revisit comes before drift exceeds what the rank-based framework's
          // T_D = 1 m accepts, as the paper's active loop closing intends.
          {0, 0},
          {6.5, 0},
          {6.5, 9},
          {0, 9},
          {0, 0},
          // Then round the left block, whose return leg re-traverses the
          // middle corridor, and out along the outer ring, ending far from the
          // start so heading drift shows as position error.
          {-6.5, 0},
          {-6.5, 9},
          {0, 9},
          {0, 0},
          {6.5, 0},
          {6.5, 9},
          {-6.5, 9},
      },
      kCornerRadiusM);
  return world;
}

// Two identical 9 m modules along x (blocks at [1.5, 7.5] + 9k), so a robot at
// (x, y) and at (x + 9, y) sees the same nearby walls; the end walls and the
// last 3 m of the long walls are unique, so the places differ in the distance.
absl::StatusOr<World> MakeAliasedWorld() {
  constexpr double kPeriod = 9.0;
  World world("aliased");
  // Ids 1xx repeat in both modules; 2xx are unique.
  for (int module = 0; module < 2; ++module) {
    const double x0 = -1.5 + module * kPeriod;
    LM_RETURN_IF_ERROR(
        AddSplitWall(world, {x0, -1.5}, {x0 + kPeriod, -1.5}, 3.0, [](int i) { return 100 + i; }));
    LM_RETURN_IF_ERROR(
        AddSplitWall(world, {x0 + kPeriod, 10.5}, {x0, 10.5}, 3.0, [](int i) { return 110 + i; }));
    const double bx0 = 1.5 + module * kPeriod, bx1 = bx0 + 6.0;
    const Point2 block[4] = {{bx0, 1.5}, {bx1, 1.5}, {bx1, 7.5}, {bx0, 7.5}};
    for (int k = 0; k < 4; ++k) {
      LM_RETURN_IF_ERROR(AddSplitWall(world, block[k], block[(k + 1) % 4], 3.0,
                                      [k](int i) { return 120 + 10 * k + i; }));
    }
  }
  int next_id = 200;
  auto fresh = [&](int) { return next_id++; };
  LM_RETURN_IF_ERROR(AddSplitWall(world, {16.5, -1.5}, {19.5, -1.5}, kMaxPieceM, fresh));
  LM_RETURN_IF_ERROR(AddSplitWall(world, {19.5, -1.5}, {19.5, 10.5}, kMaxPieceM, fresh));
  LM_RETURN_IF_ERROR(AddSplitWall(world, {19.5, 10.5}, {16.5, 10.5}, kMaxPieceM, fresh));
  LM_RETURN_IF_ERROR(AddSplitWall(world, {-1.5, 10.5}, {-1.5, -1.5}, kMaxPieceM, fresh));
  world.SetRoute(
      {
          // The outer ring, counter-clockwise from the bottom-left corner.
          {0, 0},
          {18, 0},
          {18, 9},
          {0, 9},
          {0, 0},
          // Along the first module again, up the middle corridor and along
          // the second module's top, ending far from the start.
          {9, 0},
          {9, 9},
          {18, 9},
      },
      kCornerRadiusM);
  return world;
}

// Two parallel corridors 1.5 m wide, A (centre line y = 0, the start) and B
// (y = 1.6), on either side of a double wall 0.1 m thick that ends 1.5 m
// before the outer end walls, so the robot goes round it from one corridor
// into the other. Both corridors carry the same paint in the same places --
// south walls one texture, north walls another, repeated every 3 m along
// x -- so (x, 0) looks like (x + 3k, 1.6) and like (x + 3k, 0): twins 1.6 m
// across and 3 m along. A robot whose
// estimate has drifted 0.6 m towards the other corridor is closer to the twin
// there than to any node of its own corridor, which is where T_D = 1 m lets a
// false closure through and validation has to catch it. The turnaround ends
// (x beyond +-6) are unique.
absl::StatusOr<World> MakeAliasedNearWorld() {
  // 3 m fooled the detector most often of 1.5, 2 and 3 m (10 seeds each:
  // 45, 29 and 79 false closures proposed).
  constexpr double kPeriod = 3.0;
  World world("aliased-near");
  auto same = [](int id) { return [id](int) { return id; }; };
  constexpr double kHalf = 6.0;  // The aliased stretch: x in [-6, 6].
  constexpr double kEnd = 7.5;
  // Corridor A: y in [-0.75, 0.75]; corridor B: y in [0.85, 2.35].
  LM_RETURN_IF_ERROR(AddSplitWall(world, {-kHalf, -0.75}, {kHalf, -0.75}, kPeriod, same(301)));
  LM_RETURN_IF_ERROR(AddSplitWall(world, {-kHalf, 0.75}, {kHalf, 0.75}, kPeriod, same(302)));
  LM_RETURN_IF_ERROR(AddSplitWall(world, {-kHalf, 0.85}, {kHalf, 0.85}, kPeriod, same(301)));
  LM_RETURN_IF_ERROR(AddSplitWall(world, {-kHalf, 2.35}, {kHalf, 2.35}, kPeriod, same(302)));
  LM_RETURN_IF_ERROR(world.AddWall({-kHalf, 0.75}, {-kHalf, 0.85}, 303));
  LM_RETURN_IF_ERROR(world.AddWall({kHalf, 0.75}, {kHalf, 0.85}, 303));
  int next_id = 320;
  auto fresh = [&](int) { return next_id++; };
  const Point2 east[4] = {{kHalf, -0.75}, {kEnd, -0.75}, {kEnd, 2.35}, {kHalf, 2.35}};
  const Point2 west[4] = {{-kHalf, 2.35}, {-kEnd, 2.35}, {-kEnd, -0.75}, {-kHalf, -0.75}};
  for (const Point2* end : {east, west}) {
    for (int k = 0; k < 3; ++k) {
      LM_RETURN_IF_ERROR(AddSplitWall(world, end[k], end[k + 1], 1.0, fresh));
    }
  }
  // True revisits in a 1.5 m corridor join nodes within about 1 m of each
  // other (T_D plus the width); the twins across are 1.6 m away.
  world.set_false_closure_m(1.2);
  world.SetRoute({{0, 0}, {6.75, 0}, {6.75, 1.6}, {-6.75, 1.6}, {-6.75, 0}, {0, 0}},
                 kCornerRadiusM * 0.6);
  return world;
}

}  // namespace

absl::StatusOr<World> MakeWorld(std::string_view name) {
  if (name == "loop") return MakeLoopWorld();
  if (name == "aliased") return MakeAliasedWorld();
  if (name == "aliased-near") return MakeAliasedNearWorld();
  return absl::NotFoundError(absl::StrCat("no simulator world named \"", std::string(name),
                                          "\" (known: loop, aliased, aliased-near)"));
}

std::vector<std::string> WorldNames() { return {"loop", "aliased", "aliased-near"}; }

}  // namespace loopmap::sim
