// The LMDscandata field machine: what each decoded field value does (lmd_decoder.hpp).

#include "lmd_decoder.hpp"

#include <cstdint>
#include <cstdio>
#include <string_view>

#include "deliver_scan.hpp"
#include "navmap/geometry/angles.hpp"
#include "navmap/limits.hpp"

namespace navmap::live::detail {
namespace {

constexpr double kTenThousandthDegRad = kDeg / 10000.0;

}  // namespace

void LmdDecoder::Value(std::uint64_t v, std::string_view text) {
  const auto u32 = static_cast<std::uint32_t>(v);
  switch (field_) {
    case Field::kTelegramCounter:
      header_.telegram_counter = u32;
      break;
    case Field::kScanCounter:
      header_.scan_counter = u32;
      break;
    case Field::kTimeStartup:
      header_.time_since_startup_us = u32;
      header_.has_scanner_time = true;
      break;
    case Field::kReserved:  // the layer angle, int16 in 1/100 degree (0: one layer)
      Layer(static_cast<std::int16_t>(static_cast<std::uint16_t>(v & 0xFFFFU)));
      break;
    case Field::kScanFreq:
      header_.scan_frequency_centihz = u32;
      break;
    case Field::kNumEncoders:
      if (v > 0xFFFF) return Fail("bad encoder count");
      items_left_ = static_cast<int>(v);
      field_ = items_left_ > 0 ? Field::kEncPos : Field::kNumChannels;
      return;
    case Field::kEncSpeed:
      field_ = --items_left_ > 0 ? Field::kEncPos : Field::kNumChannels;
      return;
    case Field::kNumChannels:
      return Channels(v);
    case Field::kChName:
      dist_ = !eight_bit_ && !have_dist_ && text == "DIST1";
      break;
    case Field::kChScale:
      scale_ = BitsToFloat(u32);
      break;
    case Field::kChOffset:
      offset_ = BitsToFloat(u32);
      break;
    case Field::kChStart:
      start_ = static_cast<std::int32_t>(u32);
      break;
    case Field::kChStep:
      step_ = u32;
      break;
    case Field::kChCount:
      return Count(v);
    case Field::kChData:
      return Data(v);
    case Field::kTail:
      return;
    default:
      break;
  }
  field_ = static_cast<Field>(static_cast<int>(field_) + 1);
}

void LmdDecoder::Channels(std::uint64_t n) {
  if (n > 8) return Fail("more than 8 channels");
  channels_left_ = static_cast<int>(n);
  if (channels_left_ > 0) {
    field_ = Field::kChName;
  } else if (!eight_bit_) {
    eight_bit_ = true;  // on to the 8-bit block
    field_ = Field::kNumChannels;
  } else {
    field_ = Field::kTail;
  }
}

void LmdDecoder::Count(std::uint64_t n) {
  if (n > static_cast<std::uint64_t>(params_.max_beams)) return Fail("too many beams");
  items_left_ = static_cast<int>(n);
  index_ = 0;
  if (dist_) {
    if (step_ == 0 || n == 0) return Fail("bad DIST1 channel header (no step or no beams)");
    if (!DistScaleOk()) return;
    header_.start_angle_rad = static_cast<double>(start_) * kTenThousandthDegRad - kPi / 2;
    header_.angle_step_rad = static_cast<double>(step_) * kTenThousandthDegRad;
    header_.beams = items_left_;
    header_.sensor = device_.sensor;
    header_.sensor.angular_resolution_rad = header_.angle_step_rad;
    if (!other_layer_) {
      scan_.ranges_m.reserve(n);
      scan_.angles_rad.reserve(n);
      begun_ = true;
      if (cb_.on_scan_begin) cb_.on_scan_begin(header_);
    }
  }
  field_ = items_left_ > 0 ? Field::kChData : NextChannel();
}

bool LmdDecoder::DistScaleOk() {
  const double scale = scale_, offset_m = static_cast<double>(offset_) / 1000.0;
  char text[160];
  if (!(scale >= kMinDistScale && scale <= kMaxDistScale)) {
    std::snprintf(text, sizeof text, "DIST1 scale %g outside [%g, %g]", scale, kMinDistScale,
                  kMaxDistScale);
  } else if (!limits::Within(offset_m, limits::kMaxRangeM)) {
    std::snprintf(text, sizeof text, "DIST1 offset %g m beyond +-%g m (limits::kMaxRangeM)",
                  offset_m, limits::kMaxRangeM);
  } else {
    return true;
  }
  Fail("bad DIST1 scale or offset");
  reason_ = text;
  return false;
}

void LmdDecoder::Data(std::uint64_t v) {
  if (dist_ && !other_layer_) {
    const double range_m = Range(v);
    const double angle_rad = header_.start_angle_rad + index_ * header_.angle_step_rad;
    scan_.ranges_m.push_back(range_m);
    scan_.angles_rad.push_back(angle_rad);
    if (cb_.on_beam) cb_.on_beam(index_, range_m, angle_rad);
  }
  ++index_;
  if (--items_left_ > 0) return;
  if (dist_) have_dist_ = true;
  dist_ = false;
  field_ = NextChannel();
}

double LmdDecoder::Range(std::uint64_t v) {
  if (v == 0) {
    ++diag_.no_echo_beams;
    return 0.0;
  }
  const double range_m =
      (static_cast<double>(v) * static_cast<double>(scale_) + static_cast<double>(offset_)) /
      1000.0;
  if (!(range_m >= 0.0 && range_m <= limits::kMaxRangeM)) {
    ++diag_.out_of_range_beams;  // beyond any 2D scanner: no return
    return 0.0;
  }
  if (range_m > 0.0 && range_m < device_.sensor.min_range_m) ++diag_.below_min_beams;
  if (range_m >= device_.sensor.max_range_m) ++diag_.beyond_max_beams;
  return range_m;
}

void LmdDecoder::Layer(std::int16_t raw) {
  header_.layer_angle_rad = static_cast<double>(raw) * device_.layer_step_deg * kPi / 180.0;
  other_layer_ = !device_.layers.Accept(raw, device_.layer_step_deg);
}

Field LmdDecoder::NextChannel() {
  if (--channels_left_ > 0) return Field::kChName;
  if (!eight_bit_) {
    eight_bit_ = true;
    return Field::kNumChannels;
  }
  return Field::kTail;
}

void LmdDecoder::Finish() {
  begun_ = false;
  DeliverScan(scan_, header_, params_.T_robot_sensor,
              static_cast<double>(header_.time_since_startup_us) * 1e-6, "LMDscandata", cb_,
              diag_);
}

}  // namespace navmap::live::detail
