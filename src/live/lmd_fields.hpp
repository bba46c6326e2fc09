#pragma once
// Private to src/live: the LMDscandata fields in telegram order, their binary sizes, the CoLa A
// number syntax, and what the decoder takes from the connected device.

#include <cstdint>
#include <cstring>
#include <string_view>

#include "layer_filter.hpp"
#include "navmap/live/cola.hpp"

namespace navmap::live::detail {

// The LMDscandata fields, in telegram order.
enum class Field {
  kVersion,
  kDevice,
  kSerial,
  kStatus1,
  kStatus2,
  kTelegramCounter,
  kScanCounter,
  kTimeStartup,
  kTimeTransmit,
  kIn1,
  kIn2,
  kOut1,
  kOut2,
  kReserved,
  kScanFreq,
  kMeasFreq,
  kNumEncoders,
  kEncPos,
  kEncSpeed,
  kNumChannels,
  kChName,
  kChScale,
  kChOffset,
  kChStart,
  kChStep,
  kChCount,
  kChData,
  kTail,
};

// Binary size of a field (CoLa B); channel data size depends on the block.
inline int BinarySize(Field f, bool eight_bit) {
  switch (f) {
    case Field::kStatus1:
    case Field::kStatus2:
    case Field::kIn1:
    case Field::kIn2:
    case Field::kOut1:
    case Field::kOut2:
      return 1;
    case Field::kSerial:
    case Field::kTimeStartup:
    case Field::kTimeTransmit:
    case Field::kScanFreq:
    case Field::kMeasFreq:
    case Field::kEncPos:
    case Field::kChScale:
    case Field::kChOffset:
    case Field::kChStart:
      return 4;
    case Field::kChName:
      return 5;
    case Field::kChData:
      return eight_bit ? 1 : 2;
    case Field::kTail:
      return 1;
    default:
      return 2;
  }
}

inline float BitsToFloat(std::uint32_t bits) {
  float f = 0.0F;
  std::memcpy(&f, &bits, sizeof f);
  return f;
}

// Parses a CoLa A number: hexadecimal, or signed decimal with a leading '+' or '-'.
inline bool ParseNumber(std::string_view t, std::uint64_t& out) {
  if (t.empty() || t.size() > 16) return false;
  std::uint64_t v = 0;
  if (t[0] == '+' || t[0] == '-') {
    if (t.size() == 1) return false;
    for (std::size_t i = 1; i < t.size(); ++i) {
      if (t[i] < '0' || t[i] > '9') return false;
      v = v * 10 + static_cast<std::uint64_t>(t[i] - '0');
    }
    out = t[0] == '-' ? ~v + 1 : v;
    return true;
  }
  for (char c : t) {
    int d = 0;
    if (c >= '0' && c <= '9')
      d = c - '0';
    else if (c >= 'A' && c <= 'F')
      d = c - 'A' + 10;
    else if (c >= 'a' && c <= 'f')
      d = c - 'a' + 10;
    else
      return false;
    v = v * 16 + static_cast<std::uint64_t>(d);
  }
  out = v;
  return true;
}

// What the decoder takes from the connected device (ColaParser keeps it up to date).
struct DeviceContext {
  SensorModel sensor;            // the parser's model within the device's limits
  double layer_step_deg = 0.01;  // unit of the layer angle (MRS6000: 1/200 deg)
  LayerFilter layers;
};

}  // namespace navmap::live::detail
