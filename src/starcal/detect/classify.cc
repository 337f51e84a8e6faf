#include "starcal/detect/classify.h"
#include "starcal/detect/internal/gaussian.h"

#include <algorithm>
#include <cmath>

namespace starcal::detect {
namespace {


double NormalCdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

}  // namespace

double FramePsfFwhm(const std::vector<Detection>& detections) {
  std::vector<double> fwhm;
  for (const Detection& d : detections)
    if (d.flags == kFlagNone && d.snr >= 20 && std::isfinite(d.fwhm_px)) fwhm.push_back(d.fwhm_px);
  if (fwhm.size() < 5) return std::nan("");
  std::nth_element(fwhm.begin(), fwhm.begin() + fwhm.size() / 2, fwhm.end());
  return fwhm[fwhm.size() / 2];
}

int ClassifyStars(double psf_fwhm_px, std::vector<Detection>* detections) {
  const bool locus = std::isfinite(psf_fwhm_px) && psf_fwhm_px > 0;
  double p_max = 0, p_min = 0;
  if (locus) {
    // The PSF here is the fitted Gaussian (without the pixel); its fraction in one pixel.
    const double s = psf_fwhm_px / kFwhmPerSigma;
    const double centred = NormalCdf(0.5 / s) - NormalCdf(-0.5 / s), corner = NormalCdf(1.0 / s) - 0.5;
    p_max = centred * centred;
    p_min = corner * corner;
  }
  int flagged = 0;
  for (Detection& d : *detections) {
    bool not_star = (d.flags & kFlagElongated) != 0;
    if (locus && !(d.flags & kFlagSaturated)) {
      const double snr = std::max(d.snr, 1.0);
      const double t = 0.3 + 3.0 / snr;
      if (std::isfinite(d.fwhm_px)) {
        const double ratio = d.fwhm_px / psf_fwhm_px;
        not_star |= ratio > 1.0 + t || ratio < 1.0 / (1.0 + t);
      }
      if (std::isfinite(d.peak_adu) && d.flux > 0) {
        const double fraction = d.peak_adu / d.flux;
        not_star |= fraction > p_max * (1.5 + 6.0 / snr) || fraction < p_min / (2.0 + 6.0 / snr);
      }
    }
    if (not_star) {
      d.flags |= kFlagNotStar;
      ++flagged;
    }
  }
  return flagged;
}

}  // namespace starcal::detect
