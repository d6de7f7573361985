#pragma once
// IEEE 754 binary16, as DroneCAN's float16 fields carry it. Rounds to nearest, ties to even;
// overflow gives infinity, NaN stays NaN.

#include <cstdint>

namespace homeward::drivers::dronecan {

uint16_t float_to_half(float value);
float half_to_float(uint16_t half);

}  // namespace homeward::drivers::dronecan
