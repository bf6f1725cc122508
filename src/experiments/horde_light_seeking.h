// horde-light-seeking's pieces that its tests check (the experiment is
// run_horde_light_seeking, experiments.h).
#ifndef HORDE_SRC_EXPERIMENTS_HORDE_LIGHT_SEEKING_H_
#define HORDE_SRC_EXPERIMENTS_HORDE_LIGHT_SEEKING_H_

namespace horde::experiments {

// The heading (degrees, 0 = +x, counter-clockwise) that looks from (x, y)
// directly away from a light at (light_x, light_y).
double heading_away_from(double x, double y, double light_x, double light_y);

}  // namespace horde::experiments

#endif  // HORDE_SRC_EXPERIMENTS_HORDE_LIGHT_SEEKING_H_
