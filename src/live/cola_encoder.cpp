// LMDscandata telegrams from a navmap::Scan (for the scanner emulator and the tests).

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "navmap/error.hpp"
#include "navmap/geometry/angles.hpp"
#include "navmap/live/cola.hpp"

namespace navmap::live {
namespace {

// Writes fields in the protocol's representation: CoLa A hex tokens, CoLa B big endian.
class FieldWriter {
 public:
  explicit FieldWriter(ColaProtocol protocol) : ascii_(protocol == ColaProtocol::kColaA) {}

  void Text(std::string_view s) {
    Space();
    out_.append(s);
  }
  void Uint(std::uint32_t v, int bytes) {
    if (ascii_) {
      char buf[16];
      std::snprintf(buf, sizeof buf, "%X", static_cast<unsigned>(v));
      Text(buf);
      return;
    }
    for (int i = bytes - 1; i >= 0; --i) out_.push_back(static_cast<char>((v >> (8 * i)) & 0xFFU));
  }
  void Float(float f) {
    std::uint32_t bits = 0;
    std::memcpy(&bits, &f, sizeof bits);
    if (ascii_) {
      char buf[16];
      std::snprintf(buf, sizeof buf, "%08X", static_cast<unsigned>(bits));
      Text(buf);
      return;
    }
    Uint(bits, 4);
  }
  [[nodiscard]] const std::string& str() const { return out_; }

 private:
  // CoLa A separates every field by a space; CoLa B only ends the command words with one.
  void Space() {
    if (ascii_ && !out_.empty()) out_.push_back(' ');
  }
  bool ascii_;
  std::string out_;
};

std::uint16_t Quantise(double range_m, double scale, double offset_mm) {
  const double v = std::round((range_m * 1000.0 - offset_mm) / scale);
  return static_cast<std::uint16_t>(std::clamp(v, 1.0, 65535.0));
}

// The DIST1 scale of p, or (0) 1 mm, or what fits the longest valid range in 16 bits.
double DistScale(const Scan& scan, const LmdEncodeParams& p) {
  if (p.scale != 0.0F) {
    if (!(p.scale >= kMinDistScale && p.scale <= kMaxDistScale)) {
      throw InvalidArgument("EncodeLmdScandata: DIST1 scale " + std::to_string(p.scale) +
                            " outside [kMinDistScale, kMaxDistScale]");
    }
    return p.scale;
  }
  double max_mm = 0.0;
  for (std::size_t i = 0; i < scan.size(); ++i) {
    if (ClassifyBeam(scan.ranges_m[i], scan.sensor) == BeamStatus::kValid) {
      max_mm = std::max(max_mm, scan.ranges_m[i] * 1000.0);
    }
  }
  return max_mm <= 65535.0 ? 1.0 : static_cast<double>(static_cast<float>(max_mm / 65535.0 * 1.0001));
}

}  // namespace

std::vector<std::uint8_t> FrameTelegram(ColaProtocol protocol, std::string_view payload) {
  std::vector<std::uint8_t> out;
  if (protocol == ColaProtocol::kColaA) {
    out.reserve(payload.size() + 2);
    out.push_back(0x02);
    out.insert(out.end(), payload.begin(), payload.end());
    out.push_back(0x03);
    return out;
  }
  out.reserve(payload.size() + 9);
  out.assign(4, 0x02);
  const auto n = static_cast<std::uint32_t>(payload.size());
  for (int i = 3; i >= 0; --i) out.push_back(static_cast<std::uint8_t>((n >> (8 * i)) & 0xFFU));
  std::uint8_t x = 0;
  for (char c : payload) {
    out.push_back(static_cast<std::uint8_t>(c));
    x = static_cast<std::uint8_t>(x ^ static_cast<std::uint8_t>(c));
  }
  out.push_back(x);
  return out;
}

std::vector<std::uint8_t> EncodeLmdScandata(const Scan& scan, const LmdEncodeParams& p) {
  if (scan.size() == 0 || scan.angles_rad.size() != scan.size()) {
    throw InvalidArgument("EncodeLmdScandata: the scan has no beams");
  }
  const std::size_t n = scan.size();
  const double scale = DistScale(scan, p);
  const double step_rad =
      n > 1 ? (scan.angles_rad[n - 1] - scan.angles_rad[0]) / static_cast<double>(n - 1)
            : scan.sensor.angular_resolution_rad;
  const double to_tenthousandth_deg = 180.0 / kPi * 10000.0;
  const auto start =
      static_cast<std::int32_t>(std::lround((scan.angles_rad[0] + kPi / 2) * to_tenthousandth_deg));
  const auto step =
      static_cast<std::uint32_t>(std::lround(std::abs(step_rad) * to_tenthousandth_deg));

  FieldWriter w(p.protocol);
  w.Text(p.command + " LMDscandata");
  if (p.protocol == ColaProtocol::kColaB) w.Text(" ");
  w.Uint(1, 2);           // version
  w.Uint(1, 2);           // device number
  w.Uint(0x00C0FFEE, 4);  // serial number
  w.Uint(0, 1);
  w.Uint(0, 1);  // device status
  w.Uint(p.telegram_counter & 0xFFFFU, 2);
  w.Uint(p.scan_counter & 0xFFFFU, 2);
  w.Uint(p.time_us, 4);  // time since start-up
  w.Uint(p.time_us, 4);  // time of transmission
  w.Uint(0, 1);
  w.Uint(0, 1);  // inputs
  w.Uint(0, 1);
  w.Uint(0, 1);  // outputs
  w.Uint(static_cast<std::uint16_t>(p.layer_angle), 2);  // layer angle
  w.Uint(p.scan_frequency_centihz, 4);
  w.Uint(static_cast<std::uint32_t>(n) * p.scan_frequency_centihz / 100U, 4);  // measurement freq
  w.Uint(0, 2);                                                                // encoders
  w.Uint(1, 2);                                                                // 16-bit channels
  w.Text("DIST1");
  w.Float(static_cast<float>(scale));
  w.Float(p.offset_mm);
  w.Uint(static_cast<std::uint32_t>(start), 4);
  w.Uint(step, 2);
  w.Uint(static_cast<std::uint32_t>(n), 2);
  for (std::size_t i = 0; i < n; ++i) {
    const bool valid = ClassifyBeam(scan.ranges_m[i], scan.sensor) == BeamStatus::kValid;
    w.Uint(valid ? Quantise(scan.ranges_m[i], scale, p.offset_mm) : p.no_return_value, 2);
  }
  w.Uint(0, 2);  // 8-bit channels
  w.Uint(0, 2);  // position
  w.Uint(0, 2);  // name
  w.Uint(0, 2);  // comment
  w.Uint(0, 2);  // time
  w.Uint(0, 2);  // event
  return FrameTelegram(p.protocol, w.str());
}

namespace {

constexpr std::string_view kDeviceIdentReply = "sRA DeviceIdent ";

// CoLa A: the next space-separated token of `rest`, which is advanced past it.
std::string_view NextToken(std::string_view& rest) {
  const std::size_t b = rest.find_first_not_of(' ');
  if (b == std::string_view::npos) return rest = {};
  const std::size_t e = rest.find(' ', b);
  const std::string_view token = rest.substr(b, e == std::string_view::npos ? e : e - b);
  rest = e == std::string_view::npos ? std::string_view() : rest.substr(e);
  return token;
}

// The length token of a CoLa A string: hexadecimal, as every CoLa A number; some firmware
// writes it in decimal, so the token's own length decides when they differ.
bool LengthMatches(std::string_view length, std::string_view text) {
  unsigned long hex = 0, dec = 0;
  for (const char c : length) {
    const bool digit = c >= '0' && c <= '9', upper = c >= 'A' && c <= 'F';
    if (!digit && !upper) return false;
    hex = hex * 16 + static_cast<unsigned long>(digit ? c - '0' : c - 'A' + 10);
    dec = digit && dec < 1000 ? dec * 10 + static_cast<unsigned long>(c - '0') : 1UL << 20;
  }
  return length.size() <= 4 && (hex == text.size() || dec == text.size());
}

}  // namespace

std::optional<std::string> ParseDeviceIdent(std::string_view payload, ColaProtocol protocol) {
  if (payload.substr(0, kDeviceIdentReply.size()) != kDeviceIdentReply) return std::nullopt;
  std::string_view rest = payload.substr(kDeviceIdentReply.size());
  if (protocol == ColaProtocol::kColaA) {
    const std::string_view length = NextToken(rest), name = NextToken(rest);
    if (name.empty() || !LengthMatches(length, name)) return std::nullopt;
    return std::string(name);
  }
  if (rest.size() < 2) return std::nullopt;
  const auto n = static_cast<std::size_t>((static_cast<unsigned char>(rest[0]) << 8) |
                                          static_cast<unsigned char>(rest[1]));
  if (n == 0 || rest.size() < 2 + n) return std::nullopt;
  return std::string(rest.substr(2, n));
}

std::string EncodeDeviceIdent(ColaProtocol protocol, std::string_view name,
                              std::string_view version) {
  std::string out(kDeviceIdentReply);
  for (const std::string_view text : {name, version}) {
    if (protocol == ColaProtocol::kColaA) {
      char length[16];
      std::snprintf(length, sizeof length, "%zX ", text.size());
      out += length;
      out += text;
      out += ' ';
    } else {
      out += static_cast<char>((text.size() >> 8) & 0xFFU);
      out += static_cast<char>(text.size() & 0xFFU);
      out += text;
    }
  }
  if (protocol == ColaProtocol::kColaA) out.pop_back();
  return out;
}

}  // namespace navmap::live
