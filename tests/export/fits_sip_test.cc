// FITS TAN-SIP export, checked by an independent evaluation written from the conventions:
//  * SIP (Shupe et al. 2005, ASP Conf. Ser. 347, 491): u = p1 - CRPIX1, v = p2 - CRPIX2 (1-based
//    pixels), f(u, v) = sum A_p_q u^p v^q, (x, y) = CD (u + f, v + g) in degrees.
//  * TAN (Calabretta & Greisen 2002, A&A 395, 1077, eq. 54 and sec. 5.1.3): R = sqrt(x^2+y^2),
//    phi = arg(-y, x), theta = atan(180 / (pi R)); celestial from native (eq. 2) with
//    (alpha_p, delta_p) = CRVAL and phi_p = LONPOLE.
// The truth is starcal's pixel -> direction map rotated by the frame's attitude.
#include "starcal/export/fits_sip_export.h"

#include <gtest/gtest.h>
#include <cmath>
#include <map>

#include "export_test_cameras.h"
#include "starcal/core/rotation.h"

namespace starcal::exports {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::map<std::string, std::string> ParseCards(const std::string& text, bool newline_separated) {
  std::map<std::string, std::string> cards;
  const size_t step = newline_separated ? 81 : 80;
  for (size_t at = 0; at + 80 <= text.size(); at += step) {
    const std::string card = text.substr(at, 80);
    if (newline_separated) {
      EXPECT_EQ(text[at + 80], '\n');
    }
    std::string key = card.substr(0, 8);
    key.erase(key.find_last_not_of(' ') + 1);
    if (key == "END") break;
    if (card.substr(8, 2) != "= ") continue;
    std::string value = card.substr(10);
    if (value.find('\'') != std::string::npos) {
      const size_t open = value.find('\''), close = value.find('\'', open + 1);
      value = value.substr(open + 1, close - open - 1);
      value.erase(value.find_last_not_of(' ') + 1);
    } else {
      value = value.substr(0, value.find('/'));
      value.erase(0, value.find_first_not_of(' '));
      value.erase(value.find_last_not_of(' ') + 1);
    }
    cards[key] = value;
  }
  return cards;
}

double Num(const std::map<std::string, std::string>& cards, const std::string& key) {
  auto it = cards.find(key);
  EXPECT_TRUE(it != cards.end()) << key;
  return it == cards.end() ? NAN : std::stod(it->second);
}

double Sip(const std::map<std::string, std::string>& cards, const std::string& name, double u, double v) {
  const int order = static_cast<int>(Num(cards, name + "_ORDER"));
  double sum = 0;
  for (int p = 0; p <= order; ++p)
    for (int q = 0; p + q <= order; ++q) {
      auto it = cards.find(name + "_" + std::to_string(p) + "_" + std::to_string(q));
      if (it != cards.end()) sum += std::stod(it->second) * std::pow(u, p) * std::pow(v, q);
    }
  return sum;
}

// RA, Dec (radians) of a 1-based pixel by the header alone.
void PixelToSky(const std::map<std::string, std::string>& c, double p1, double p2, double* ra, double* dec) {
  const double u = p1 - Num(c, "CRPIX1"), v = p2 - Num(c, "CRPIX2");
  const double fu = u + Sip(c, "A", u, v), fv = v + Sip(c, "B", u, v);
  const double x = Num(c, "CD1_1") * fu + Num(c, "CD1_2") * fv;
  const double y = Num(c, "CD2_1") * fu + Num(c, "CD2_2") * fv;
  const double r_theta = std::hypot(x, y);
  const double phi = std::atan2(x, -y);
  const double theta = std::atan2(180.0 / kPi, r_theta);
  const double alpha_p = Num(c, "CRVAL1") * kPi / 180, delta_p = Num(c, "CRVAL2") * kPi / 180;
  const double phi_p = Num(c, "LONPOLE") * kPi / 180;
  *ra = alpha_p + std::atan2(-std::cos(theta) * std::sin(phi - phi_p),
                             std::sin(theta) * std::cos(delta_p) - std::cos(theta) * std::sin(delta_p) * std::cos(phi - phi_p));
  *dec = std::asin(std::sin(theta) * std::sin(delta_p) + std::cos(theta) * std::cos(delta_p) * std::cos(phi - phi_p));
}

// 1-based pixel of a sky direction with the inverse polynomials: gnomonic standard
// coordinates, CD^-1, then u = U + AP(U, V).
Eigen::Vector2d SkyToPixel(const std::map<std::string, std::string>& c, double ra, double dec) {
  const double a0 = Num(c, "CRVAL1") * kPi / 180, d0 = Num(c, "CRVAL2") * kPi / 180;
  const double den = std::sin(dec) * std::sin(d0) + std::cos(dec) * std::cos(d0) * std::cos(ra - a0);
  const double xi = std::cos(dec) * std::sin(ra - a0) / den * 180 / kPi;
  const double eta = (std::sin(dec) * std::cos(d0) - std::cos(dec) * std::sin(d0) * std::cos(ra - a0)) / den * 180 / kPi;
  Eigen::Matrix2d cd;
  cd << Num(c, "CD1_1"), Num(c, "CD1_2"), Num(c, "CD2_1"), Num(c, "CD2_2");
  const Eigen::Vector2d uv = cd.inverse() * Eigen::Vector2d(xi, eta);
  return Eigen::Vector2d(uv.x() + Sip(c, "AP", uv.x(), uv.y()) + Num(c, "CRPIX1"),
                         uv.y() + Sip(c, "BP", uv.x(), uv.y()) + Num(c, "CRPIX2"));
}

struct SipErrors {
  double forward_max_px = 0, inverse_max_px = 0;
};

SipErrors Check(const camera::CameraModel& model, const Eigen::Quaterniond& cam_from_icrs, bool newline_separated) {
  const SipWcs wcs = ComputeSipWcs(model, cam_from_icrs, FitsSipOptions());
  const std::string text = FitsSipHeader(wcs, {{"DATE-OBS", "2016-07-02T21:00:00.000"}}, newline_separated);
  if (!newline_separated) {
    EXPECT_EQ(text.size() % 2880, 0u);
  }
  const auto cards = ParseCards(text, newline_separated);
  EXPECT_EQ(cards.at("CTYPE1"), "RA---TAN-SIP");
  EXPECT_EQ(cards.at("CTYPE2"), "DEC--TAN-SIP");
  EXPECT_EQ(cards.at("DATE-OBS"), "2016-07-02T21:00:00.000");
  EXPECT_EQ(cards.count("A_1_0") + cards.count("A_0_0") + cards.count("B_0_1"), 0u);
  const double px_per_rad = model.focal_length_mm / model.sensor.pixel_pitch_mm();
  SipErrors e;
  std::vector<Eigen::Vector2d> pixels = camera::PixelGridPx(model.sensor, 41, 31);
  for (const auto& px : testing::RandomPixels(model.sensor, 1000, 8)) pixels.push_back(px);
  for (const auto& px : pixels) {
    double ra, dec;
    PixelToSky(cards, px.x() + 1.0, px.y() + 1.0, &ra, &dec);  // FITS pixels are 1-based
    const Eigen::Vector3d truth = cam_from_icrs.conjugate() * model.DirectionFromPixel(px);
    const Eigen::Vector3d sip = UnitVectorFromRaDec(ra, dec);
    e.forward_max_px = std::max(e.forward_max_px, std::atan2(truth.cross(sip).norm(), truth.dot(sip)) * px_per_rad);
    double ra_t, dec_t;
    RaDecFromVector(truth, &ra_t, &dec_t);
    e.inverse_max_px = std::max(e.inverse_max_px, (SkyToPixel(cards, ra_t, dec_t) - (px + Eigen::Vector2d::Ones())).norm());
  }
  // The header's own inverse statement holds (its grid differs from these pixels).
  EXPECT_LT(e.inverse_max_px, 1.5 * wcs.inverse_max_px + 1e-6);
  return e;
}

TEST(FitsSipExport, PolynomialCameraWithinAHundredthOfAPixel) {
  const camera::CameraModel model = testing::OgvtPolynomial(5, 4, 3.0);
  Pointing pointing{1.2, 0.6, 0.4};
  const SipErrors e = Check(model, CamFromIcrsFromPointing(pointing), false);
  EXPECT_LT(e.forward_max_px, 0.01);
  EXPECT_LT(e.inverse_max_px, 0.01);
  std::printf("polynomial degree 5: forward max %.2e px, inverse max %.2e px\n", e.forward_max_px, e.inverse_max_px);
}

TEST(FitsSipExport, BrownConradyCameraAndMirroredAndSouthernAttitudes) {
  const camera::CameraModel model = testing::OgvtBrownConrady();
  // Southern sky, roll 200 deg, text form.
  const SipErrors e = Check(model, CamFromIcrsFromPointing(Pointing{4.9, -1.1, 3.5}), true);
  EXPECT_LT(e.forward_max_px, 0.01);
  EXPECT_LT(e.inverse_max_px, 0.01);
  std::printf("Brown-Conrady (3.5 px): forward max %.2e px, inverse max %.2e px\n", e.forward_max_px, e.inverse_max_px);
  // Near RA = 0 (wrap) and close to the pole.
  const SipErrors near_pole = Check(model, CamFromIcrsFromPointing(Pointing{0.001, 1.45, -0.3}), true);
  EXPECT_LT(near_pole.forward_max_px, 0.01);
}

TEST(FitsSipExport, ReferencePixelIsOneBasedBoresightAndCdIsThePlateScale) {
  const camera::CameraModel model = testing::OgvtPolynomial(5, 9, 2.0);
  const Eigen::Quaterniond q = CamFromIcrsFromPointing(Pointing{0.5, 0.2, 0.0});
  const SipWcs wcs = ComputeSipWcs(model, q, FitsSipOptions());
  const Eigen::Vector2d boresight_px = *model.PixelFromDirection(Eigen::Vector3d::UnitZ());
  EXPECT_NEAR(wcs.crpix.x(), boresight_px.x() + 1.0, 1e-9);
  EXPECT_NEAR(wcs.crpix.y(), boresight_px.y() + 1.0, 1e-9);
  EXPECT_NEAR(wcs.crval_deg.x(), 0.5 * 180 / kPi, 1e-9);
  EXPECT_NEAR(wcs.crval_deg.y(), 0.2 * 180 / kPi, 1e-9);
  // Roll 0: camera +X is east (increasing RA), +Y north; scale 6.4 um / 124.87 mm per px,
  // up to the local distortion slope (a few 1e-4).
  const double scale_deg = 0.0064 / 124.87 * 180 / kPi;
  EXPECT_NEAR(wcs.cd_deg(0, 0) / scale_deg, 1.0, 2e-3);
  EXPECT_NEAR(wcs.cd_deg(1, 1) / scale_deg, 1.0, 2e-3);
  EXPECT_NEAR(wcs.cd_deg(0, 1) / scale_deg, 0.0, 2e-3);
}

TEST(FitsSipExport, RejectsPoleAndBadQuaternion) {
  const camera::CameraModel model = testing::OgvtBrownConrady();
  EXPECT_THROW(ComputeSipWcs(model, CamFromIcrsFromPointing(Pointing{0.0, kPi / 2, 0.0}), FitsSipOptions()),
               SolveError);
  EXPECT_THROW(ComputeSipWcs(model, Eigen::Quaterniond(2, 0, 0, 0), FitsSipOptions()), OptionsError);
}

// String cards (fuzz_export_frames' finding): a value is printable ASCII of at most 68
// characters once quotes are doubled, else the header would hold a card cut before its closing
// quote or bytes FITS forbids.
TEST(FitsSipExport, StringValuesThatDoNotFitOneCardAreRefused) {
  const SipWcs wcs = ComputeSipWcs(testing::OgvtBrownConrady(), CamFromIcrsFromPointing(Pointing{1.0, 0.3, 0.2}),
                                   FitsSipOptions());
  const std::string longest(68, 'a');
  const auto cards = ParseCards(FitsSipHeader(wcs, {{"FRAMEID", longest}}, true), true);
  EXPECT_EQ(cards.at("FRAMEID"), longest);
  EXPECT_TRUE(FitsStringValueFits(longest));
  EXPECT_TRUE(FitsStringValueFits(std::string(33, '\'') + "ab"));  // 66 + 2
  EXPECT_FALSE(FitsStringValueFits(std::string(34, '\'') + "a"));  // 68 + 1
  EXPECT_FALSE(FitsStringValueFits(longest + "a"));
  EXPECT_FALSE(FitsStringValueFits("f\xff" "01"));
  EXPECT_FALSE(FitsStringValueFits("f\n01"));
  EXPECT_THROW(FitsSipHeader(wcs, {{"FRAMEID", longest + "a"}}, true), OptionsError);
  EXPECT_THROW(FitsSipHeader(wcs, {{"DATE-OBS", "2016-07-02\t21:00"}}, false), OptionsError);
}

// A flipped readout parity: CD carries the mirror (its determinant changes sign), and the header,
// evaluated by the independent TAN-SIP code above, maps pixels as the flipped model + attitude.
TEST(FitsSipExport, FlippedParityMirrorsCdAndMapsPixelsLikeTheModel) {
  for (const camera::CameraModel& normal : {testing::OgvtPolynomial(5, 4, 3.0), testing::OgvtBrownConrady()}) {
    camera::CameraModel flipped = normal;
    flipped.sensor.parity = Parity::kFlipped;
    const Eigen::Quaterniond q = CamFromIcrsFromPointing(Pointing{1.2, 0.6, 0.4});
    const SipErrors e = Check(flipped, q, true);
    EXPECT_LT(e.forward_max_px, 0.01);
    EXPECT_LT(e.inverse_max_px, 0.01);
    const SipWcs n = ComputeSipWcs(normal, q, FitsSipOptions()), f = ComputeSipWcs(flipped, q, FitsSipOptions());
    EXPECT_LT(n.cd_deg.determinant() * f.cd_deg.determinant(), 0.0);
    EXPECT_NEAR(f.crpix.x(), 5121.0 - n.crpix.x(), 1e-6);  // 1-based: x' + 1 = W - x
    EXPECT_NEAR(f.crpix.y(), n.crpix.y(), 1e-6);
    for (const auto& px : testing::RandomPixels(normal.sensor, 50, 3)) {
      const Eigen::Vector3d a = SipDirectionIcrs(n, px);
      const Eigen::Vector3d b = SipDirectionIcrs(f, Eigen::Vector2d(5119.0 - px.x(), px.y()));
      EXPECT_LT(std::atan2(a.cross(b).norm(), a.dot(b)) * normal.focal_length_mm / normal.sensor.pixel_pitch_mm(), 0.01);
    }
    std::printf("flipped %s: forward max %.2e px, inverse max %.2e px, det CD %.3e (normal %.3e) deg^2\n",
                camera::DistortionKindName(normal.distortion_kind), e.forward_max_px, e.inverse_max_px,
                f.cd_deg.determinant(), n.cd_deg.determinant());
  }
}

}  // namespace
}  // namespace starcal::exports
