#pragma once
// Private to src/live: the LMDscandata field machine behind ColaParser. It decodes one frame's
// payload byte by byte (the command words, then the fields; see include/navmap/live/cola.hpp)
// and calls the StreamCallbacks as soon as each beam, and then the scan, is complete. The bytes
// are taken here; each decoded field value goes to the machine in lmd_decoder.cpp.

#include <cstdint>
#include <string>
#include <string_view>

#include "lmd_fields.hpp"
#include "navmap/live/cola.hpp"

namespace navmap::live::detail {

// Decodes one frame's payload, byte by byte: the command words, then the fields.
class LmdDecoder {
 public:
  LmdDecoder(const ColaParserParams& params, DeviceContext& device, const StreamCallbacks& cb,
             StreamDiagnostics& diag)
      : params_(params), device_(device), cb_(cb), diag_(diag) {}

  void Begin() {
    head_.clear();
    words_ = 0;
    scan_mode_ = false;
    failed_ = false;
    reason_.clear();
    field_ = Field::kVersion;
    token_.clear();
    raw_ = 0;
    raw_bytes_ = 0;
    eight_bit_ = false;
    channels_left_ = 0;
    items_left_ = 0;
    dist_ = false;
    have_dist_ = false;
    begun_ = false;
    other_layer_ = false;
    scan_ = Scan{};
    header_ = ScanHeader{};
  }

  void Byte(std::uint8_t b) {
    if (failed_) return;
    if (words_ < 2) return Head(b);
    if (!scan_mode_) {
      head_.push_back(static_cast<char>(b));
      return;
    }
    if (params_.protocol == ColaProtocol::kColaA) return AsciiByte(b);
    BinaryByte(b);
  }

  // The frame ended; `intact`: framing and checksum are right, else `reason` says what failed.
  void End(bool intact, const char* reason) {
    if (intact && !failed_ && params_.protocol == ColaProtocol::kColaA && scan_mode_ &&
        !token_.empty()) {
      Token();
    }
    if (!intact) return Abort(reason);  // counted by the framing, once
    if (failed_) {
      ++diag_.malformed;  // counted only now: a frame that also fails its checksum is one error
      diag_.last_error = reason_;
      return;
    }
    if (!scan_mode_) {
      ++diag_.other_telegrams;
      if (cb_.on_telegram) cb_.on_telegram(head_);
      return;
    }
    if (!have_dist_) {
      ++diag_.malformed;
      diag_.last_error = "telegram ends before its DIST1 channel is complete";
      return Abort("telegram ends before its DIST1 channel is complete");
    }
    if (other_layer_) {
      ++diag_.other_layer_scans;
      return;
    }
    Finish();
  }

  // The frame is abandoned (counted by the caller).
  void Abort(const char* reason) {
    failed_ = true;
    if (begun_) {
      begun_ = false;
      ++diag_.aborted_scans;
      if (cb_.on_scan_aborted) cb_.on_scan_aborted(reason);
    }
  }

 private:
  // The content cannot be decoded; counted as malformed (with `reason`) when the frame ends
  // intact.
  void Fail(const char* reason) {
    if (!failed_) reason_ = reason;
    Abort(reason);
  }

  // The first two space-separated words: command type and name.
  void Head(std::uint8_t b) {
    if (b == ' ') {
      ++words_;
      if (words_ == 2) {
        scan_mode_ = head_ == "sSN LMDscandata" || head_ == "sRA LMDscandata";
      }
    }
    if (head_.size() > 64) {
      words_ = 2;  // not a command we know: keep it as an opaque telegram
    }
    head_.push_back(static_cast<char>(b));
  }

  void AsciiByte(std::uint8_t b) {
    if (field_ == Field::kTail) return;
    if (b == ' ') {
      if (!token_.empty()) Token();
      return;
    }
    if (token_.size() >= 32) return Fail("CoLa A token too long");
    token_.push_back(static_cast<char>(b));
  }

  void Token() {
    std::uint64_t v = 0;
    if (field_ == Field::kChName) {
      Value(0, token_);
    } else if (field_ == Field::kTail) {
      // skipped
    } else if (!ParseNumber(token_, v)) {
      token_.clear();
      return Fail("CoLa A field is not a number");
    } else {
      Value(v, {});
    }
    token_.clear();
  }

  void BinaryByte(std::uint8_t b) {
    if (field_ == Field::kTail) return;
    if (field_ == Field::kChName) {
      token_.push_back(static_cast<char>(b));
      if (token_.size() == 5) {
        Value(0, token_);
        token_.clear();
      }
      return;
    }
    raw_ = (raw_ << 8) | b;
    if (++raw_bytes_ < BinarySize(field_, eight_bit_)) return;
    const std::uint64_t v = raw_;
    raw_ = 0;
    raw_bytes_ = 0;
    Value(v, {});
  }

  // One decoded field value; advances the field machine.
  void Value(std::uint64_t v, std::string_view text);
  void Channels(std::uint64_t n);
  void Count(std::uint64_t n);

  // The scale and offset of a DIST1 channel, against their documented ranges (cola.hpp).
  bool DistScaleOk();
  void Data(std::uint64_t v);

  // A DIST1 value in metres: value * scale + offset is millimetres (see cola.hpp for the
  // offset's unit). 0 is no echo (counted), and so is anything beyond limits::kMaxRangeM
  // (counted apart). Readings outside the sensor model's range (the device's, when known) are
  // counted here and classified by the model.
  double Range(std::uint64_t v);

  // The telegram's layer: its scan is delivered only if the selection takes it.
  void Layer(std::int16_t raw);
  Field NextChannel();
  void Finish();

  const ColaParserParams& params_;
  DeviceContext& device_;
  const StreamCallbacks& cb_;
  StreamDiagnostics& diag_;
  std::string head_;
  int words_ = 0;
  bool scan_mode_ = false, failed_ = false;
  std::string reason_;  // why the frame failed to decode
  Field field_ = Field::kVersion;
  std::string token_;
  std::uint64_t raw_ = 0;
  int raw_bytes_ = 0;
  bool eight_bit_ = false;
  int channels_left_ = 0, items_left_ = 0, index_ = 0;
  bool dist_ = false, have_dist_ = false, begun_ = false;
  bool other_layer_ = false;  // a layer the selection skips: decoded, not delivered
  float scale_ = 1.0F, offset_ = 0.0F;
  std::int32_t start_ = 0;
  std::uint32_t step_ = 0;
  Scan scan_;
  ScanHeader header_;
};

}  // namespace navmap::live::detail
