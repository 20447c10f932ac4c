#pragma once
// Vector types shared by the HIL libraries (the same Eigen types as the model seam).
#include "scv/model/discrete_model.hpp"

namespace scv::hil {

using Vec2 = scv::model::Vec2;  // [delta_f, delta_c], rad
using Vec4 = scv::model::Vec4;  // [z, w, theta, q] in m, m/s, rad, rad/s

// Channel order of sensors and of the state vector.
enum SensorChannel : int { kZ = 0, kW = 1, kTheta = 2, kQ = 3 };
inline constexpr const char* kSensorChannelNames[4] = {"z", "w", "theta", "q"};
// Channel order of the actuators and of u.
enum ActuatorChannel : int { kFin = 0, kCavitator = 1 };
inline constexpr const char* kActuatorChannelNames[2] = {"fin", "cavitator"};

}  // namespace scv::hil
