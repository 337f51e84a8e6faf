// A downstream program: loads a calibration.json (starcal::Calibration) and maps pixels to camera-frame unit vectors
// and back, through the installed starcal package only.
//   map_pixels CALIBRATION.json PIXELS.csv   (PIXELS.csv: header line, then x_px,y_px rows)
// Prints x_px,y_px,X,Y,Z,round_trip_px per pixel (17 significant digits), round_trip_px being
// |PixelFromDirection(DirectionFromPixel(p)) - p|.
#include <starcal/starcal.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: map_pixels CALIBRATION.json PIXELS.csv\n");
    return 2;
  }
  try {
    const starcal::Calibration calibration = starcal::Calibration::Load(argv[1]);
    std::ifstream pixels(argv[2]);
    if (!pixels) throw starcal::InputError(argv[2], "cannot open");
    std::string line;
    std::getline(pixels, line);  // header
    std::printf("x_px,y_px,X,Y,Z,round_trip_px\n");
    while (std::getline(pixels, line)) {
      if (line.empty()) continue;
      std::istringstream fields(line);
      char comma = 0;
      Eigen::Vector2d pixel_px;
      if (!(fields >> pixel_px.x() >> comma >> pixel_px.y()) || comma != ',')
        throw starcal::InputError(argv[2], "bad row: " + line);
      const Eigen::Vector3d direction = calibration.DirectionFromPixel(pixel_px);
      const double round_trip_px = (calibration.PixelFromDirection(direction) - pixel_px).norm();
      std::printf("%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", pixel_px.x(), pixel_px.y(), direction.x(),
                  direction.y(), direction.z(), round_trip_px);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "map_pixels: %s\n", e.what());
    return 1;
  }
  return 0;
}
