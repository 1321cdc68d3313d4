// Recognising an X2 set from its bogie pattern and finding the cabin-car bogie.
//
// X2 distances between bogie centres (published; docs/train_types.md): power car 8.975 m; power
// car to first coach 8.0125 m ((17.75 - 8.975)/2 + (24.95 - 17.7)/2); within a coach or the
// cabin car 17.7 m; between coaches 7.25 m (24.95 - 17.7). The cabin-car bogie is the outer
// bogie of the driving trailer, at the end opposite the power car (conventions.md).
#pragma once

#include <string>
#include <vector>

#include "core/monitor/bogie_detection.hpp"
#include "core/status.hpp"

namespace railcm {

struct TrainLayout {
  bool is_x2 = false;
  bool power_car_first = false;
  int n_cars = 0;          // cars whose bogies the recording holds, when is_x2
  int cabin_bogie = -1;    // index into the bogie list, or -1
  std::string note;        // why the set is not an X2, or why there is no cabin bogie
};

// X2 distances between neighbouring bogie centres, m.
inline constexpr double kX2PowerCar = 8.975;
inline constexpr double kX2PowerToCoach = 8.0125;
inline constexpr double kX2WithinCar = 17.7;
inline constexpr double kX2BetweenCars = 7.25;
inline constexpr double kX2CarLength = 24.95;

// Relative tolerance when the position in the set says which distance a gap must be (speed error
// plus detection scatter: a violent impact can pull a detected centre by half a metre).
inline constexpr double kRecognitionTolerance = 0.10;

// duration: the recording's length in s; speed in m/s.
TrainLayout recognise_x2(const std::vector<BogiePassage>& bogies, double duration, double speed);

}  // namespace railcm
