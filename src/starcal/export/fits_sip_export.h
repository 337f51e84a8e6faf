#pragma once
// FITS WCS header with the TAN-SIP convention (Shupe et al. 2005, ASP Conf. Ser. 347, 491;
// Calabretta & Greisen 2002, A&A 395, 1077) for one frame: the calibrated camera and the
// frame's cam_from_icrs attitude.
//
//   (u, v) = (p1 - CRPIX1, p2 - CRPIX2)      FITS 1-based pixel p minus the reference pixel
//   (x, y) = CD ((u, v) + (f(u, v), g(u, v))),  f = sum A_p_q u^p v^q, g = sum B_p_q u^p v^q
//   (x, y) in degrees -> TAN (gnomonic) deprojection about CRVAL with LONPOLE = 180.
//
// Derivation from the starcal model (camera_model.h): the pixel p* whose direction is the
// boresight (+Z) is the reference pixel (CRPIX = p* + 1), its ICRS direction is CRVAL; the
// standard coordinates (xi east, eta north) of a direction are a rotation of its camera
// tangent-plane point (X/Z, Y/Z) = TangentPlaneMm(p) / f; CD = (180/pi)(pitch / f) M P (I + P J P)
// with M that rotation, P = diag(c, 1) the readout parity (c = -1 flipped, +1 normal;
// sensor_geometry.h) and J the Jacobian of D at p*, so that the SIP polynomials have no
// constant or linear terms. A flipped parity is thus carried by the sign of det CD. Because D is a polynomial of the measured position (exactly, also
// for Brown-Conrady), f and g are its exact re-expansion about p* (A_ORDER = the degree of D,
// at least 2). AP/BP (the inverse, pixel-of-sky) are a least-squares fit over the sensor.
#include <Eigen/Geometry>
#include <map>
#include <string>

#include "starcal/camera/camera_model.h"
#include "starcal/export/polynomial2.h"

namespace starcal::exports {

// Options of ComputeSipWcs.
struct FitsSipOptions {
  int inverse_order = 0;        // AP/BP order; 0: forward order + 2 (at most 9)
  int inverse_grid_cols = 97;   // grid over the sensor the inverse is fitted on
  int inverse_grid_rows = 73;
  bool IsValid(std::string* error) const;
};

// A TAN-SIP WCS, in FITS terms.
struct SipWcs {
  int naxis1 = 0, naxis2 = 0;
  Eigen::Vector2d crpix = Eigen::Vector2d::Zero();   // 1-based reference pixel
  Eigen::Vector2d crval_deg = Eigen::Vector2d::Zero(); // RA, Dec of the reference pixel (ICRS)
  Eigen::Matrix2d cd_deg = Eigen::Matrix2d::Zero();  // CDi_j, degrees per pixel
  Polynomial2 a{2}, b{2};      // forward SIP (terms with p + q >= 2)
  Polynomial2 ap{2}, bp{2};    // inverse SIP
  double inverse_rms_px = 0.0; // inverse fit error over the sensor (pixel of sky vs pixel)
  double inverse_max_px = 0.0;
};

// The TAN-SIP WCS of a frame. Throws OptionsError for bad options or model, SolveError when the
// boresight is outside the image model's domain or at a celestial pole (east undefined).
SipWcs ComputeSipWcs(const camera::CameraModel& model, const Eigen::Quaterniond& cam_from_icrs,
                     const FitsSipOptions& options);

// The header text: 80-character cards (SIMPLE/NAXIS=0 primary header of a data-less file, the
// WCS keywords, A/B/AP/BP, comments), ending with END and padded to a 2880-byte block.
// newline_separated: one card per line (text form); else a FITS file padded to 2880 bytes.
// `keywords` adds string cards (e.g. DATE-OBS, FRAMEID); keys are up to 8 characters. Throws
// OptionsError for a value that is not a FitsStringValueFits one.
std::string FitsSipHeader(const SipWcs& wcs, const std::map<std::string, std::string>& keywords,
                          bool newline_separated);

// True when `text` can be a FITS string value on one 80-character card: printable ASCII
// (0x20-0x7e) only, at most 68 characters once each quote is doubled (FITS 4.0, sec. 4.2.1.1).
bool FitsStringValueFits(const std::string& text);

// ICRS unit vector of a 0-based pixel according to the SIP forward polynomials, by the
// equations above (used to measure the export; the tests use their own implementation).
Eigen::Vector3d SipDirectionIcrs(const SipWcs& wcs, const Eigen::Vector2d& px0);

}  // namespace starcal::exports
