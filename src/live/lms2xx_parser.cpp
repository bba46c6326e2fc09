// The incremental LMS2xx parser: framing and resynchronisation here, the 0xB0 measured-value
// decoder below. See include/navmap/live/lms2xx.hpp for the telegram layout.

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "byte_window.hpp"
#include "deliver_scan.hpp"
#include "navmap/error.hpp"
#include "navmap/geometry/angles.hpp"
#include "navmap/limits.hpp"
#include "navmap/live/lms2xx.hpp"

namespace navmap::live {
namespace {

constexpr std::size_t kHeaderBytes = 4;    // STX, address, length
constexpr std::size_t kFrameOverhead = 6;  // header + CRC
static_assert(kLms2xxMaxFrameBytes == 0xFFFF + kFrameOverhead);

bool IsReply(Lms2xxDirection d) { return d == Lms2xxDirection::kSensorToHost; }

// The angular step of an n-value telegram when the parameters give none (0 if unknown).
double InferStepRad(int n) {
  switch (n) {
    case 181:
    case 101:
      return 1.0 * kDeg;
    case 361:
    case 201:
      return 0.5 * kDeg;
    case 401:
      return 0.25 * kDeg;
    default:
      return 0.0;
  }
}

}  // namespace

std::vector<Violation> Lms2xxParserParams::Validate() const {
  std::vector<Violation> v = params::ValidateFields(*this);
  // The fields the table cannot express (see Table<Lms2xxParserParams>).
  const bool reply = IsReply(direction);
  if (address != kLms2xxAnyAddress && address != kLms2xxDefaultAddress &&
      (address < 0 || address > 0xFF || (address >= 0x80) != reply)) {
    v.push_back({"Lms2xxParserParams.address", std::to_string(address),
                 reply ? "must be -1 (any), -2 (default) or in [0x80, 0xFF] for scanner replies"
                       : "must be -1 (any), -2 (default) or in [0x00, 0x7F] for host requests"});
  }
  if (!(sensor.max_range_m > 0.0 && sensor.max_range_m <= limits::kMaxRangeM)) {
    v.push_back({"Lms2xxParserParams.sensor.max_range_m", std::to_string(sensor.max_range_m),
                 "must be in (0, 1000] (limits::kMaxRangeM)"});
  }
  const auto bits = static_cast<int>(range_bits);
  if (bits < 13 || bits > 15) {
    v.push_back({"Lms2xxParserParams.range_bits", std::to_string(bits),
                 "must be 13 (8 m / 80 m modes), 14 (16 m) or 15 (32 m)"});
  }
  return v;
}

Lms2xxRequest ClassifyLms2xxRequest(std::string_view payload) {
  if (payload == std::string_view("\x20\x24", 2)) return Lms2xxRequest::kStartContinuous;
  if (payload == std::string_view("\x20\x25", 2)) return Lms2xxRequest::kStop;
  if (Lms2xxRequestedBaud(payload) != 0) return Lms2xxRequest::kSetBaud;
  return Lms2xxRequest::kOther;
}

// Decodes one frame's body (command, data, status) byte by byte and calls the StreamCallbacks
// as soon as each beam, and then the scan, is complete.
class Lms2xxParser::Decoder {
 public:
  Decoder(const Lms2xxParserParams& params, const StreamCallbacks& cb, StreamDiagnostics& diag)
      : params_(params), cb_(cb), diag_(diag) {}

  void Begin(std::size_t length) {
    length_ = length;
    measurement_ = false;
    failed_ = false;
    begun_ = false;
    word_ = 0;
  }

  // Body byte k (0: the command) of the frame.
  void Byte(std::size_t k, std::uint8_t b) {
    if (k == 0) {
      measurement_ = IsReply(params_.direction) && b == kLms2xxMeasurementReply;
      return;
    }
    if (!measurement_ || failed_) return;
    if (k == length_ - 1) {
      status_ = b;
      return;
    }
    word_ = static_cast<std::uint16_t>(k % 2 == 1 ? b : word_ | (b << 8));
    if (k % 2 == 1) return;
    if (k == 2) return Count(word_);
    const int index = static_cast<int>(k / 2) - 2;
    if (index < header_.beams) Value(index, word_);
  }

  [[nodiscard]] bool measurement() const { return measurement_; }

  // The frame ended intact (counted by the framing); `payload` is its body, if not a measurement.
  // An intact frame has ended; a measurement's status goes into `last_status` and `counts`.
  void End(const std::string& payload, std::uint8_t& last_status, Lms2xxStatusCounts& counts) {
    if (!measurement_) {
      ++diag_.other_telegrams;
      if (cb_.on_telegram) cb_.on_telegram(payload);
      return;
    }
    if (!begun_) {  // the count word was bad or missing
      ++diag_.malformed;
      diag_.last_error = "0xB0 telegram with a bad count word (count, unit or length)";
      return;
    }
    last_status = status_;
    counts.Count(status_);
    Finish();
  }

  // The frame is abandoned (counted by the caller).
  void Abort(const char* reason) {
    failed_ = true;
    if (!begun_) return;
    begun_ = false;
    ++diag_.aborted_scans;
    if (cb_.on_scan_aborted) cb_.on_scan_aborted(reason);
  }

 private:
  // The count word: number of values, raster, unit; checked against the frame's length.
  void Count(std::uint16_t word) {
    const int n = word & 0x3FF;
    const int unit = word >> 14;
    const std::size_t values_end = 4 + 2 * static_cast<std::size_t>(n);  // with the status
    const double step = params_.angle_step_rad > 0.0 ? params_.angle_step_rad : InferStepRad(n);
    // 0 or 2 index bytes may follow the values; counted as malformed if the frame ends intact.
    const bool length_ok = length_ == values_end || length_ == values_end + 2;
    if (n == 0 || !length_ok || unit > 1 || step <= 0.0) {
      failed_ = true;
      return;
    }
    unit_m_ = unit == 0 ? 0.01 : 0.001;
    const int raster = (word >> 11) & 0x3;
    header_ = ScanHeader{};
    header_.telegram_counter = static_cast<std::uint32_t>(diag_.telegrams);
    header_.scan_counter = static_cast<std::uint32_t>(diag_.scans);
    header_.angle_step_rad = step;
    header_.start_angle_rad = -0.5 * (n - 1) * step + 0.25 * raster * kDeg;
    header_.beams = n;
    header_.sensor = params_.sensor;
    header_.sensor.angular_resolution_rad = step;
    scan_ = Scan{};
    scan_.ranges_m.reserve(static_cast<std::size_t>(n));
    scan_.angles_rad.reserve(static_cast<std::size_t>(n));
    begun_ = true;
    if (cb_.on_scan_begin) cb_.on_scan_begin(header_);
  }

  void Value(int index, std::uint16_t word) {
    const std::uint16_t code = word & Lms2xxNotValid(params_.range_bits);  // the range bits
    const std::uint16_t above_max = Lms2xxAboveMaxRange(params_.range_bits);
    double range_m = static_cast<double>(code) * unit_m_;
    if (code == above_max)
      range_m = params_.sensor.max_range_m;
    else if (code > above_max)
      range_m = 0.0;
    const double angle_rad = header_.start_angle_rad + index * header_.angle_step_rad;
    scan_.ranges_m.push_back(range_m);
    scan_.angles_rad.push_back(angle_rad);
    if (cb_.on_beam) cb_.on_beam(index, range_m, angle_rad);
  }

  void Finish() {
    begun_ = false;
    // The telegram has no clock: the receiver stamps the scan.
    detail::DeliverScan(scan_, header_, params_.T_robot_sensor, 0.0, "LMS2xx", cb_, diag_);
  }

  const Lms2xxParserParams& params_;
  const StreamCallbacks& cb_;
  StreamDiagnostics& diag_;
  std::size_t length_ = 0;
  bool measurement_ = false, failed_ = false, begun_ = false;
  std::uint16_t word_ = 0;
  std::uint8_t status_ = 0;
  double unit_m_ = 0.01;
  Scan scan_;
  ScanHeader header_;
};

struct Lms2xxParser::Window : detail::ByteWindow<std::uint16_t> {};

namespace {

constexpr std::uint16_t kCrcPolynomial = 0x8005;

// v * x mod the polynomial: one shift of SICK's CRC register.
std::uint16_t TimesX(std::uint16_t v) {
  const bool carry = (v & 0x8000U) != 0;
  v = static_cast<std::uint16_t>(v << 1);
  return carry ? static_cast<std::uint16_t>(v ^ kCrcPolynomial) : v;
}

// a * b mod the polynomial (GF(2)), by Horner's rule over b's bits.
std::uint16_t TimesMod(std::uint16_t a, std::uint16_t b) {
  std::uint16_t r = 0;
  for (int i = 15; i >= 0; --i) {
    r = TimesX(r);
    if (((b >> i) & 1U) != 0) r = static_cast<std::uint16_t>(r ^ a);
  }
  return r;
}

// The CRC register after `b`, as Lms2xxCrc16 runs it over the whole stream.
std::uint16_t CrcStep(std::uint16_t r, std::uint8_t previous, std::uint8_t b) {
  return static_cast<std::uint16_t>(TimesX(r) ^ ((previous << 8) | b));
}

}  // namespace

Lms2xxParser::Lms2xxParser(const Lms2xxParserParams& params, StreamCallbacks callbacks)
    : params_(params), callbacks_(std::move(callbacks)), window_(std::make_unique<Window>()) {
  ThrowIfInvalid(params_.Validate());
  decoder_ = std::make_unique<Decoder>(params_, callbacks_, diag_);
  x_pow_.resize(params_.max_telegram_bytes + 1);
  x_pow_[0] = 1;
  for (std::size_t k = 1; k < x_pow_.size(); ++k) x_pow_[k] = TimesX(x_pow_[k - 1]);
}

Lms2xxParser::~Lms2xxParser() = default;

void Lms2xxParser::Feed(const std::uint8_t* data, std::size_t size) {
  diag_.bytes += static_cast<long>(size);
  window_->Append(data, size, CrcStep);
  Advance();
}

void Lms2xxParser::Reset() {
  if (front_.active) {
    ++diag_.truncated;
    diag_.last_error = "frame truncated";
    if (front_.live) decoder_->Abort("frame truncated");
    front_ = {};
  }
  diag_.garbage_bytes += static_cast<long>(window_->end() - scan_);
  scan_ = window_->end();
  covered_until_ = std::max(covered_until_, scan_);
  window_->Clear();
}

// Tries candidates in stream order until one waits for bytes; see the file comment of
// lms2xx.hpp and byte_window.hpp.
void Lms2xxParser::Advance() {
  for (;;) {
    if (front_.active ? !Settle() : !NextCandidate()) break;
  }
  window_->DropBefore(scan_);
}

// Tries scan_ as a frame start: STX, then the address (second byte), then the command and
// length (fifth byte); an implausible one is not a frame, an impossible length is counted as
// oversized. False when the bytes needed have not arrived.
bool Lms2xxParser::NextCandidate() {
  const Window& w = *window_;
  const bool reply = IsReply(params_.direction);
  if (scan_ >= w.end()) return false;
  const std::uint8_t b = w[scan_];
  if (b != kLms2xxStx) {
    // A byte searched again after a failed candidate was inside a frame: not an ACK.
    if (reply && scan_ >= covered_until_ && (b == kLms2xxAck || b == kLms2xxNak)) {
      ++diag_.telegrams;
      ++diag_.other_telegrams;
    } else {
      ++diag_.garbage_bytes;
    }
    ++scan_;
    return true;
  }
  if (scan_ + 1 >= w.end()) return false;
  const int address = w[scan_ + 1];
  bool ok = address == params_.address;
  if (params_.address == kLms2xxAnyAddress) ok = (address >= 0x80) == reply;
  if (params_.address == kLms2xxDefaultAddress) ok = address == (reply ? 0x80 : 0x00);
  if (!ok) {
    Reject(scan_ + 2);
    return true;
  }
  if (scan_ + kHeaderBytes >= w.end()) return false;
  const std::uint8_t command = w[scan_ + kHeaderBytes];
  const std::size_t length = w[scan_ + 2] | (static_cast<std::size_t>(w[scan_ + 3]) << 8);
  if ((command >= 0x80) != reply) {
    Reject(scan_ + kHeaderBytes + 1);
    return true;
  }
  if (length < (reply ? 2U : 1U) || length + kFrameOverhead > params_.max_telegram_bytes) {
    ++diag_.oversized;
    diag_.last_error = "LMS2xx length " + std::to_string(length) + " outside [" +
                       (reply ? "2" : "1") + ", " +
                       std::to_string(params_.max_telegram_bytes - kFrameOverhead) + "]";
    Reject(scan_ + kHeaderBytes + 1);
    return true;
  }
  front_.active = true;
  front_.start = scan_;
  front_.body = scan_ + kHeaderBytes;
  front_.crc = front_.body + length;
  front_.fed = front_.body;
  // Bytes already decoded for an earlier candidate are not decoded again until this one's
  // CRC is known to be right.
  front_.live = front_.body >= decoded_until_;
  if (front_.live) decoder_->Begin(length);
  return true;
}

// Feeds a live candidate's new bytes to the decoder; once its CRC is there, accepts or rejects
// it. False when it waits for bytes.
bool Lms2xxParser::Settle() {
  const Window& w = *window_;
  if (front_.live) {
    const std::uint64_t until = std::min(w.end(), front_.crc);
    for (; front_.fed < until; ++front_.fed)
      decoder_->Byte(front_.fed - front_.body, w[front_.fed]);
    decoded_until_ = std::max(decoded_until_, until);
  }
  if (w.end() < front_.crc + 2) return false;
  if (CrcMatches()) {
    Accept();
    return true;
  }
  ++diag_.checksum_errors;
  diag_.last_error = "bad CRC";
  if (front_.live) decoder_->Abort("bad CRC");
  Reject(front_.crc + 2);
  return true;
}

// CRC[h, e) = R_e + x^(e-h) R_h + x^(e-h-1) (byte[h-1] << 8): the stream's register R
// started at h with the byte before h taken as 0, as Lms2xxCrc16 does for a frame.
bool Lms2xxParser::CrcMatches() const {
  const Window& w = *window_;
  const std::uint64_t h = front_.start, e = front_.crc;
  const auto n = static_cast<std::size_t>(e - h);
  const auto before = static_cast<std::uint16_t>(w.Before(h) << 8);
  const auto crc = static_cast<std::uint16_t>(w.prefix(e) ^ TimesMod(x_pow_[n], w.prefix(h)) ^
                                              TimesMod(x_pow_[n - 1], before));
  const auto sent = static_cast<std::uint16_t>(w[e] | (w[e + 1] << 8));
  return crc == sent;
}

void Lms2xxParser::Accept() {
  const Window& w = *window_;
  ++diag_.telegrams;
  const auto length = static_cast<std::size_t>(front_.crc - front_.body);
  if (!front_.live) {
    decoder_->Begin(length);
    for (std::uint64_t p = front_.body; p < front_.crc; ++p) decoder_->Byte(p - front_.body, w[p]);
  }
  std::string payload;  // for on_telegram
  if (!decoder_->measurement())
    payload.assign(reinterpret_cast<const char*>(w.data(front_.body)), length);
  scan_ = front_.crc + 2;
  front_ = {};
  decoder_->End(payload, last_status_, status_counts_);
}

// The candidate at scan_ is not a frame: its STX is garbage, the bytes after it (up to
// `covered_until`, the last one it took) are searched again.
void Lms2xxParser::Reject(std::uint64_t covered_until) {
  ++diag_.garbage_bytes;
  covered_until_ = std::max(covered_until_, covered_until);
  scan_ = (front_.active ? front_.start : scan_) + 1;
  front_ = {};
}

}  // namespace navmap::live
