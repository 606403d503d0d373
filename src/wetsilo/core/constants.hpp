#pragma once

namespace wetsilo {
inline constexpr double kPi = 3.14159265358979323846;
}
