// Which train passed, and how fast: the passage's axles matched against a train catalogue.
//
// 1. Axles, on a speed ladder. The recording's quasi-static band (deformation wavelengths 20 m
//    to 1.5 m, below the crossing impacts) is made for kLadderTop, kLadderTop / kLadderStep, ...
//    m/s (the slower bands on copies of the detection signal at 1/2 to 1/8 of its rate); in each,
//    the axle pulses are the local maxima that reach kAxleShare of the typical pulse, their
//    times refined between samples, and only speeds within kLadderStep^±½ of the band's own
//    are read from them.
// 2. The pattern. Read along a speed profile, the axle times give distances between neighbouring
//    axles; a train type predicts them (within a vehicle, and from one vehicle's last axle to
//    the next one's first). Dynamic programming over the type's axle slots (every vehicle of
//    every group, units either way round, and for groups of up to 12 vehicles the count so far)
//    finds the reading of the axles as consecutive slots that fits best; the recording may start
//    or end mid-train where it shows less than kMinEndClearance of quiet track. At a degraded
//    crossing a violent impact can displace an axle's pulse or add a weak one beside it: a
//    reading may pass over such pulses (kIrregularCost, kAxlesPerIrregular), checking the
//    distance across them. Speeds tried: each of the type's neighbour distances over the first
//    and the middle axle interval.
// 3. The speed. Along a reading each axle's position in the train is known; position against
//    time is fitted by a quadratic (a speed change within the passage) and the reading read
//    again along the fit. It is accepted when the fit's distances between bogie centres are
//    within kGapToleranceFixed + kGapToleranceShare × d of the type's, and within each bogie
//    within kWheelbaseToleranceFixed + kWheelbaseToleranceShare × d (the overlap of two axles'
//    pulses pulls their peaks together or apart; the pull cancels in the bogie's centre). The
//    speed is the fit's mean over the recorded axles. A clipped recording's reading must not
//    span more clipping bursts than its axles can make.
// 4. The verdict. No type accepted: 'unknown'. 'unknown' too, because a wrong speed is worse than
//    none, when the vehicles in view are, scaled, another type's (a cut train of coaches whose
//    proportions are a freight wagon's), or when another type fits at another speed even with
//    kDoubtScale times the tolerances. More than one at one speed: the best, when its centre
//    distances fit clearly better (kAmbiguityChi2); else 'unknown' (ambiguous).
//    An unknown train has no speed.
// 5. Clipped recordings. Each strike of a wheel at the nose that clips loses an impulse as large
//    as an axle's whole quasi-static pulse, and the band then shows no train. When a clipped
//    recording's band gives no reading, its strikes (impact_times.hpp), one per wheelset, are read
//    instead as steps 2-4 read pulses, with every distance within the wheels' landing spread
//    (kImpactLandingSpread) and, against near misses, the RMS of the bogie centres about the
//    type's within kImpactCentreRmsShare of the strikes' own scatter.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/monitor/bogie_detection.hpp"
#include "core/monitor/impact_times.hpp"
#include "core/monitor/saturation.hpp"
#include "core/monitor/train_catalogue.hpp"
#include "core/status.hpp"

namespace railcm {

// The speed ladder: quasi-static bands made for kLadderTop, kLadderTop / kLadderStep, ... m/s.
inline constexpr double kLadderTop = 90.0;
inline constexpr double kLadderStep = 1.5;
inline constexpr double kLadderOverlap = 1.22;
inline constexpr double kAxleShare = 0.3;       // of the 75th percentile of the pulse heights
// An accepted reading's neighbour distances are within kGapToleranceFixed + kGapToleranceShare × d.
inline constexpr double kGapToleranceFixed = 0.15;  // m
inline constexpr double kGapToleranceShare = 0.008;
// Between two axles that are each alone (two-axle wagons), no neighbour's pulse pulls at either.
inline constexpr double kSingleAxleToleranceFixed = 0.08;  // m
inline constexpr double kClippedToleranceScale = 1.6;
inline constexpr double kBurstsPerAxle = 1.25;
inline constexpr int kSpareBursts = 2;
inline constexpr double kWheelbaseToleranceFixed = 0.1;  // m, within a bogie
inline constexpr double kWheelbaseToleranceShare = 0.1;
// Two types that both fit: the better decides when its reading's n centre distances have squared
// errors n (rms2² - rms1²) above kAmbiguityChi2 σ² below the other's, σ the scatter of a centre
// distance as detected.
inline constexpr double kAmbiguityChi2 = 9.0;
inline constexpr double kCentreDistanceSigma = 0.03;  // m
// Another type that fits with kDoubtScale times the tolerances at a speed more than
// kSpeedAgreement away: always 'unknown'.
inline constexpr double kSpeedAgreement = 0.01;
inline constexpr double kDoubtScale = 1.5;
inline constexpr int kMinRecognisedAxles = 6;
// A reading from the strikes: the RMS of its bogie centres about the type's within this many times
// the strikes' own scatter.
inline constexpr double kImpactCentreRmsShare = 1.8;
// A violent impact at a degraded crossing can displace an axle's pulse by more than half a metre
// or add a weak pulse of its own (below kWeakPulseShare of the median pulse). A reading may pass
// over such pulses, at kIrregularCost squared scale units each (the distance across them is
// checked instead), at most one per kAxlesPerIrregular axles read (and at least one).
inline constexpr double kWeakPulseShare = 0.7;
inline constexpr double kIrregularCost = 9.0;
inline constexpr int kAxlesPerIrregular = 6;
// More pulses than any train has axles (a 2 km freight train has about 600) are not read.
inline constexpr int kMaxReadAxles = 2000;
// Quiet travel before the first (after the last) axle that shows the train's end, m: more than
// any gap between neighbouring axles of a catalogue vehicle.
inline constexpr double kMinEndClearance = 16.0;

struct AxleReading {
  double time = 0;     // s
  int vehicle = 0;     // 0 = the first vehicle in time whose axles the recording holds
  int vehicle_type = 0;  // index into TrainCatalogue::vehicles()
  bool reversed = false;  // the vehicle runs rear end first (relative to its listing)
  int axle = 0;        // index into its vehicle type's axles (as listed)
  double position = 0; // m along the train from the first recorded axle, as the type places it
  bool displaced = false;  // its pulse was displaced (by a violent impact): its time is not used
};

struct TrainRecognition {
  std::string train_type = "unknown";
  int train_index = -1;            // into TrainCatalogue::trains(), or -1
  std::optional<double> speed;     // m/s, mean over the recorded axles; none when unknown
  double speed_change = 0;         // relative change of speed from the first to the last axle
  int vehicles = 0;                // vehicles with an axle in the recording
  double confidence = 0;           // 0..1: 1 - RMS distance error over its tolerance
  double rms_error = 0;            // m, of the neighbour distances
  bool ambiguous = false;          // more than one type fits about as well
  bool settled_by_report = false;  // it did, and the reported type (one of them) was taken
  int displaced_axles = 0;         // axles read whose pulses were displaced (times not used)
  int spurious_pulses = 0;         // weak pulses read as no axle
  bool from_strikes = false;       // read from the crossing strikes (a clipped recording's band showed none)
  bool starts_in_view = false;     // the recording shows quiet track before the first axle
  bool ends_in_view = false;       // ... and after the last
  std::vector<double> axle_times;  // s, as detected (the strikes' times when from_strikes)
  std::vector<AxleReading> axles;  // the accepted reading, when recognised
  std::string note;                // why unknown
};

// Never fails on a bad recording (it is 'unknown'); fails only when the detection signal is
// unusable (too short for the filters).
// The catalogue's axle slots are made once, for many passages (safe to share between threads:
// recognise() is const). It keeps a reference to the catalogue, which must outlive it.
class TrainRecogniser {
 public:
  explicit TrainRecogniser(const TrainCatalogue& catalogue);
  ~TrainRecogniser();
  TrainRecogniser(const TrainRecogniser&) = delete;
  TrainRecogniser& operator=(const TrainRecogniser&) = delete;
  // clipping: the recording's clipping bursts and crossing strikes (saturation.hpp:
  // clipping_marks), empty when it did not clip. A clipped recording's distance tolerances are kClippedToleranceScale times
  // as wide (a clipped impact bends the quasi-static band), and a reading is refused whose span
  // holds more bursts than kBurstsPerAxle times its axles plus kSpareBursts (each axle's impact
  // clips at most once: more bursts are axles that a band for too low a speed merged).
  // reported_type: the train type the source reported (empty: none). When the axles fit it and
  // another type equally (step 4's ambiguities), its reading is taken, with settled_by_report.
  // When the clipped recording's band gives no
  // reading, the axles are read from the strikes instead, with distance tolerances of the wheels'
  // landing spread (kImpactLandingSpread) and the bogie centres' scatter about the type's within
  // kImpactCentreRmsShare of theirs.
  Status recognise(const DetectionSignal& signal, TrainRecognition& out,
                   const ClippingMarks& clipping = {}, const std::string& reported_type = {}) const;
  const TrainCatalogue& catalogue() const { return catalogue_; }

 private:
  struct Slots;
  const TrainCatalogue& catalogue_;
  std::unique_ptr<const Slots> slots_;
};

// Axles of one vehicle closer than this form a bogie (the others are bogies of their own).
inline constexpr double kMaxBogieWheelbase = 4.0;  // m

// The reference bogie's passage (its centre and 10 m of travel around it) of the first vehicle of
// the type's reference_vehicle in time whose bogie the recording holds whole; none when the type
// has no reference bogie or the recording holds none. Where the reference vehicle has the
// geometry of another vehicle of its formation (the X2's driving trailer and its coaches), the
// axles cannot tell which one it is: then only a bogie at an end of the train that the recording
// shows counts (the X2's cabin-car bogie at the end opposite the power car).
std::optional<BogiePassage> reference_bogie(const TrainRecognition& r, const TrainCatalogue& catalogue,
                                            double duration);


}  // namespace railcm
