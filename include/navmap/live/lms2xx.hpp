#pragma once
/// @file
/// SICK LMS2xx (LMS200/211/221/291) and PLS binary telegrams over a serial line, with no I/O of
/// their own: an incremental byte-fed parser of measured-value telegrams (reply 0xB0) and an
/// encoder of measured values and host requests, for emulators and tests.
///
/// Source: SICK "Telegram listing LMS2xx" (8007954, 2006-08; "TL"), cross-checked against the
/// sicktoolbox, Player sicklms200, MRPT CSickLaserSerial and ROS sicktoolbox_wrapper drivers.
///
/// Frame (TL §4.2): STX (0x02), address, length (uint16 LE), command, data, [status], CRC-16
/// (uint16 LE). Requests (host -> scanner) have address 0x00 (broadcast) or the unit's address
/// 1..127 and no status byte; length = command + data. Replies (scanner -> host) have address
/// 0x80 | unit address (0x80 for the default unit), command = request command + 0x80 (0x20 ->
/// 0xA0, ...; 0xB0 = measured values), and end with a status byte counted in the length
/// (TL: 812 bytes for the longest ordinary frame, 2 more with scan indices). The CRC covers STX
/// through the status byte (TL §9): a 16-bit register shifted left once per byte, XORed with
/// 0x8005 when the bit shifted out is set, then XORed with (previous byte << 8 | byte); starting
/// at 0, no reflection, no final XOR. The scanner also sends single-byte ACK (0x06) / NAK
/// (0x15) before answering a request. STX, ACK and NAK may occur inside frames.
///
/// Reply 0xB0 (TL §7.5), data: a uint16 LE word (bits 0-9: the number of values n; bit 10
/// reserved; bits 11-12: partial-scan raster, 0.25° per step; bit 13: partial scan; bits
/// 14-15: unit, 00 = cm, 01 = mm, 1x reserved), n uint16 LE values, 0 or 2 index bytes
/// (if the scanner is configured to send scan/telegram indices), the status byte. The low bits
/// of a value are the range, the others flags whose meaning depends on the measuring mode
/// (field A/B/C, dazzle or reflector level), ignored: 13 range bits in the 8 m / 80 m modes
/// (the default), 14 in the 16 m modes and 15 in the 32 m modes (Lms2xxRangeBits; the
/// scanner's configuration, not in the telegram). The top nine codes of the range field are
/// special (TL §10.8 lists them for 13 bits; the 14 / 15-bit modes are read alike): the ninth
/// from the top (0x1FF7 for 13 bits) "above the maximum range" becomes range =
/// sensor.max_range_m (BeamStatus::kMaxRange); the others (0x1FFF not valid, 0x1FFE dazzled,
/// 0x1FFD overflow, 0x1FFB low signal-to-noise, 0x1FFA channel 1 error, the rest reserved)
/// become range 0 (BeamStatus::kNonPositive).
///
/// The telegram has no angles. Beams are centred on the forward axis: beam i is at
/// -(n - 1) · step / 2 + raster · 0.25° + i · step in the sensor frame (0 ahead, counter-
/// clockwise; SICK's frame has 90° ahead and the 100° variant spans 40°..140°, TL §7.5.2), so
/// the first beam is on the right. The step comes from Lms2xxParserParams::angle_step_rad or,
/// when that is 0, from the count: 181 -> 1° over 180°, 361 -> 0.5° / 180°, 101 -> 1° / 100°,
/// 201 -> 0.5° / 100°, 401 -> 0.25° / 100°; other counts are malformed.
///
/// Resynchronisation: an STX starts a candidate frame only if its address, command and length
/// are plausible for the direction; a candidate that fails (implausible header, oversized
/// length, bad CRC) is dropped and the search resumes at the byte after its STX, through the
/// bytes it had swallowed, so a corrupt or cut frame loses at most itself. The search is linear
/// in the bytes received: the swallowed bytes are not fed through the parser again, and a
/// candidate's CRC comes in O(1) from a running CRC register over the stream (the CRC is linear
/// over GF(2): CRC[h, e) = R_e + x^(e-h) R_h + x^(e-h-1) (byte[h-1] << 8) mod the polynomial).
/// A frame cut by a new one cannot be told from data (0x02 is a valid data byte): it shows up as
/// a checksum error once its length is complete, and holds back the frames after it until then
/// (they are then decoded at once, their CRC known right). Bytes are accounted
/// as: bytes = garbage_bytes + bytes of intact frames + ACK/NAK bytes (the bytes of a failed
/// candidate, or of a frame cut by Reset(), are garbage). ACK and NAK bytes between frames (not
/// re-scanned ones) count as telegrams and other_telegrams, without on_telegram. See
/// live/scan_stream.hpp for what all parsers guarantee.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "navmap/error.hpp"
#include "navmap/geometry/angles.hpp"
#include "navmap/geometry/pose2.hpp"
#include "navmap/live/scan_stream.hpp"
#include "navmap/params/table.hpp"
#include "navmap/scan/scan.hpp"

namespace navmap::live {

constexpr std::uint8_t kLms2xxStx = 0x02;
constexpr std::uint8_t kLms2xxAck = 0x06;
constexpr std::uint8_t kLms2xxNak = 0x15;
constexpr std::uint8_t kLms2xxMeasurementReply = 0xB0;  ///< the measured-values telegram
constexpr std::uint16_t kLms2xxAboveMaxRange = 0x1FF7;  ///< range code "above the maximum"
constexpr std::uint16_t kLms2xxNotValid = 0x1FFF;       ///< range code "measurement not valid"
constexpr int kLms2xxAnyAddress = -1;      ///< Lms2xxParserParams::address: any of the direction
constexpr int kLms2xxDefaultAddress = -2;  ///< the default unit: 0x80 (replies), 0x00 (requests)

/// Unit of the measured values (bits 14-15 of the count word).
enum class Lms2xxUnit : std::uint8_t {
  kCentimetre = 0,  ///< 1 cm, up to 81.82 m
  kMillimetre = 1,  ///< 1 mm, up to 8.182 m
};

/// How many low bits of a measured value are the range: the scanner's measuring mode.
enum class Lms2xxRangeBits : std::uint8_t {
  k13 = 13,  ///< 8 m (mm) / 80 m (cm) modes, the default; 3 flag bits
  k14 = 14,  ///< 16 m modes (mm); 2 flag bits
  k15 = 15,  ///< 32 m modes (mm); 1 flag bit
};
/// The code "above the maximum range" for `bits` range bits: 0x1FF7, 0x3FF7 or 0x7FF7.
constexpr std::uint16_t Lms2xxAboveMaxRange(Lms2xxRangeBits bits) {
  return static_cast<std::uint16_t>((1U << static_cast<unsigned>(bits)) - 9U);
}
/// The code "measurement not valid" for `bits` range bits: 0x1FFF, 0x3FFF or 0x7FFF.
constexpr std::uint16_t Lms2xxNotValid(Lms2xxRangeBits bits) {
  return static_cast<std::uint16_t>((1U << static_cast<unsigned>(bits)) - 1U);
}
/// The range bits of a measuring range of 8 or 80, 16 or 32 m; false for any other.
bool Lms2xxRangeBitsOf(double measuring_range_m, Lms2xxRangeBits& out);

/// "cm" or "mm".
const char* ToString(Lms2xxUnit unit);
/// Parses "cm" / "mm"; returns false for anything else.
bool ParseLms2xxUnit(std::string_view name, Lms2xxUnit& out);

/// Which side's frames a stream carries.
enum class Lms2xxDirection : std::uint8_t {
  /// Replies of a scanner: address 0x80..0xFF, command >= 0x80, a status byte; 0xB0 telegrams
  /// become scans, other replies go to on_telegram.
  kSensorToHost,
  /// Requests of a host (for an emulator): address 0x00..0x7F, command < 0x80, no status byte;
  /// every frame goes to on_telegram (see ClassifyLms2xxRequest).
  kHostToSensor,
};

struct Lms2xxParserParams {
  Lms2xxDirection direction = Lms2xxDirection::kSensorToHost;  ///< the stream's direction
  /// The address byte a frame must carry: 0..255 and of the direction; kLms2xxDefaultAddress
  /// (0x80 for replies, 0x00 for broadcast requests, the only ones sicktoolbox, Player and MRPT
  /// use); or kLms2xxAnyAddress (0x80..0xFF, 0x00..0x7F), which resynchronises less well: more
  /// byte pairs inside frames look like a header.
  int address = kLms2xxDefaultAddress;
  /// Classifies the beams of completed scans; its angular resolution is replaced by the step.
  /// max_range_m (> 0) is also the range reported for the code "above the maximum range".
  SensorModel sensor;
  Pose2 T_robot_sensor;  ///< mounting, copied into every completed scan
  /// Angle between beams [rad], in [0, pi]; 0 infers it from the count (see the file comment).
  double angle_step_rad = 0.0;
  /// Frames (STX to CRC) longer than this are dropped as oversized, in [8, 65541] (the 16-bit
  /// length field's limit, below limits::kMaxTelegramBytes).
  std::size_t max_telegram_bytes = 1024;
  /// The range bits of the scanner's measuring mode (13: 8 m / 80 m, 14: 16 m, 15: 32 m).
  Lms2xxRangeBits range_bits = Lms2xxRangeBits::k13;

  /// Every broken rule, one Violation per field ("Lms2xxParserParams.<field>").
  [[nodiscard]] std::vector<Violation> Validate() const;
};

/// The largest frame, STX to CRC: the 16-bit length field's limit plus header and CRC.
constexpr std::size_t kLms2xxMaxFrameBytes = 0xFFFF + 6;

}  // namespace navmap::live

namespace navmap {
/// The plain numbers. Validate() checks address (sentinels, and a range that depends on
/// direction), sensor.max_range_m (SensorModel has no table: the rule is this parser's) and
/// range_bits (an enum a cast may have filled with any value) by hand.
template <>
struct params::Table<live::Lms2xxParserParams> {
  static constexpr const char* kName = "Lms2xxParserParams";
  using L = live::Lms2xxParserParams;
  using R = params::Range<L>;
  static constexpr auto kFields = std::make_tuple(
      params::Number("angle_step_rad", &L::angle_step_rad, "rad",
                     R::Ge(0).Le(kPi, "pi"),
                     "angle between beams; 0 infers it from the count"),
      params::Number("max_telegram_bytes", &L::max_telegram_bytes, "bytes",
                     R::Ge(8).Le(static_cast<double>(live::kLms2xxMaxFrameBytes)),
                     "longer frames (STX to CRC) are dropped as oversized"));
};
}  // namespace navmap

namespace navmap::live {

/// What the status bytes of the intact 0xB0 telegrams said (TL §8), a count per telegram: bits
/// 0-2 the severity (0 none, 1 information, 2 warning, 3 error, 4 fatal; 5-7 reserved, counted
/// as fatal), bit 6 implausible measured values, bit 7 a polluted front screen.
struct Lms2xxStatusCounts {
  long info = 0;
  long warnings = 0;
  long errors = 0;
  long fatal = 0;
  long implausible = 0;  ///< bit 6
  long pollution = 0;    ///< bit 7
  /// Counts one status byte.
  void Count(std::uint8_t status) {
    const int severity = status & 0x7;
    info += severity == 1 ? 1 : 0;
    warnings += severity == 2 ? 1 : 0;
    errors += severity == 3 ? 1 : 0;
    fatal += severity >= 4 ? 1 : 0;
    implausible += (status & 0x40) != 0 ? 1 : 0;
    pollution += (status & 0x80) != 0 ? 1 : 0;
  }
  [[nodiscard]] long any() const {
    return info + warnings + errors + fatal + implausible + pollution;
  }
};

/// Incremental parser of an LMS2xx byte stream: feed it arbitrary chunks.
class Lms2xxParser final : public TelegramParser {
 public:
  /// Throws InvalidArgument listing every violation of params.Validate().
  Lms2xxParser(const Lms2xxParserParams& params, StreamCallbacks callbacks);
  ~Lms2xxParser() override;

  using TelegramParser::Feed;
  void Feed(const std::uint8_t* data, std::size_t size) override;
  void Reset() override;
  [[nodiscard]] const StreamDiagnostics& diagnostics() const override { return diag_; }
  [[nodiscard]] const Lms2xxParserParams& params() const { return params_; }
  /// The status byte of the last intact 0xB0 telegram, 0 before the first.
  [[nodiscard]] std::uint8_t last_status() const { return last_status_; }
  /// What the status bytes of all intact 0xB0 telegrams said. The scans are delivered all the
  /// same: the status describes the scanner, not one scan's values.
  [[nodiscard]] const Lms2xxStatusCounts& status_counts() const { return status_counts_; }

 private:
  class Decoder;
  struct Window;
  // A candidate frame whose header is plausible: its STX, body (command on) and CRC, by
  // stream offset.
  struct Candidate {
    bool active = false;
    bool live = false;  // decoded as its bytes arrive (its bytes were never decoded before)
    std::uint64_t start = 0, body = 0, crc = 0, fed = 0;
  };
  void Advance();
  bool NextCandidate();
  bool Settle();
  [[nodiscard]] bool CrcMatches() const;
  void Accept();
  void Reject(std::uint64_t covered_until);

  Lms2xxParserParams params_;
  StreamCallbacks callbacks_;
  StreamDiagnostics diag_;
  std::unique_ptr<Decoder> decoder_;
  std::unique_ptr<Window> window_;     // the bytes from scan_ on, with the running CRC register
  std::vector<std::uint16_t> x_pow_;  // x^k mod SICK's CRC polynomial, k <= max_telegram_bytes
  std::uint64_t scan_ = 0;            // the next stream offset to try as a frame start
  std::uint64_t decoded_until_ = 0;   // bytes before this were fed to a live decoder
  std::uint64_t covered_until_ = 0;   // bytes before this were inside a failed candidate
  Candidate front_;                   // the first candidate at or after scan_
  std::uint8_t last_status_ = 0;
  Lms2xxStatusCounts status_counts_;
};

/// A host request recognised by ClassifyLms2xxRequest.
enum class Lms2xxRequest : std::uint8_t {
  kOther,            ///< any other request
  kStartContinuous,  ///< 20 24: continuous output of all measured values (0xB0 replies)
  kStop,             ///< 20 25: monitoring mode, measured values only on request
  kSetBaud,          ///< 20 42 / 41 / 40 / 48: line speed 9600 / 19200 / 38400 / 500000 baud
};

/// Classifies the payload (command + data) of a request frame, as given to on_telegram by a
/// kHostToSensor parser.
Lms2xxRequest ClassifyLms2xxRequest(std::string_view payload);

/// SICK's CRC-16 of `size` bytes (see the file comment); frames carry it low byte first.
std::uint16_t Lms2xxCrc16(const std::uint8_t* data, std::size_t size);

/// A complete frame: STX, address, length, command, data, CRC. `data` is everything after the
/// command; for replies it ends with the status byte. Throws InvalidArgument if the length does
/// not fit 16 bits.
std::vector<std::uint8_t> FrameLms2xxTelegram(std::uint8_t address, std::uint8_t command,
                                              const std::vector<std::uint8_t>& data = {});

/// The host's request 20 24 (start continuous output of all values): 02 00 02 00 20 24 34 08.
std::vector<std::uint8_t> Lms2xxRequestContinuous(std::uint8_t address = 0x00);
/// The host's request 20 25 (stop continuous output): 02 00 02 00 20 25 35 08.
std::vector<std::uint8_t> Lms2xxRequestStop(std::uint8_t address = 0x00);
/// The host's request to change the line speed, 20 42 / 20 41 / 20 40 / 20 48 for 9600 /
/// 19200 / 38400 / 500000 baud (TL §7.1, operating modes 0x40..0x48; 500000 needs the RS-422
/// interface). The scanner ACKs it and replies A0 at the old speed, then uses the new one until
/// it is powered off: it always starts at 9600. Throws InvalidArgument for any other speed.
std::vector<std::uint8_t> Lms2xxRequestBaud(unsigned baud, std::uint8_t address = 0x00);
/// True for the speeds Lms2xxRequestBaud can ask for: 9600, 19200, 38400 and 500000 baud.
bool IsLms2xxBaud(unsigned baud);
/// The speed a request payload (command + data) asks for, 0 if it is not a speed change.
unsigned Lms2xxRequestedBaud(std::string_view payload);
/// True when `answer` (the bytes a scanner sent after a request) holds the scanner's whole
/// answer to a mode change: an ACK and then an intact A0 reply frame, or a NAK (refused).
bool Lms2xxIsModeChangeAnswer(const std::vector<std::uint8_t>& answer);
/// The speed an LMS2xx starts at after power-up [baud].
constexpr unsigned kLms2xxPowerUpBaud = 9600;

/// The scanner's reply A0 00 <status> to a successful mode change (after its ACK):
/// 02 80 03 00 A0 00 10 16 0A for the defaults (TL Table 7-20).
std::vector<std::uint8_t> Lms2xxModeChangeReply(std::uint8_t address = 0x80,
                                                std::uint8_t status = 0x10);

struct Lms2xxEncodeParams {
  Lms2xxUnit unit = Lms2xxUnit::kCentimetre;          ///< unit of the values
  std::uint8_t address = 0x80;                        ///< reply address of the default unit
  std::uint8_t status = 0x10;                         ///< status byte, as in TL's example replies
  Lms2xxRangeBits range_bits = Lms2xxRangeBits::k13;  ///< the measuring mode's range bits
};

/// Encodes `scan` (1..1023 beams, in increasing angle) as a framed 0xB0 reply. Valid ranges are
/// quantised to the unit (at least 1); valid ranges too long for the range bits and kMaxRange
/// beams become "above the maximum range" (0x1FF7 for 13 bits), other invalid beams "not
/// valid" (0x1FFF); the flag bits are 0. The
/// angles are not encoded (see the file comment). Throws InvalidArgument for an empty scan or
/// more than 1023 beams.
std::vector<std::uint8_t> EncodeLms2xxMeasurement(const Scan& scan,
                                                  const Lms2xxEncodeParams& params);

}  // namespace navmap::live
