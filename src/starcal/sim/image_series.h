#pragma once
// Rendered images of a simulated series (`starcal simulate --images`): every frame's true star
// positions drawn with image::RenderStarImage (pixel-integrated Gaussian PSF, sky, dark
// current, hot pixels, photon and read noise, full well), signal from the star's V magnitude,
// the exposure, the aperture and the quantum efficiency, written as 16-bit FITS. Optionally
// also "exact-noise" detections: the true positions plus Gaussian noise of exactly the
// Cramer-Rao bound of each rendered star (the reference a perfect centroider would reach).
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "starcal/image/render.h"
#include "starcal/series/manifest.h"

namespace starcal::sim {

struct SimulationOptions;
struct SimulatedFrame;

// Optics, sensor and sky of rendered frames. Defaults: the OG-VT (f/4, CMV20000 CMOS).
struct ImageSeriesOptions {
  bool enabled = false;               // render images (frames reference "image")
  bool also_detections = false;       // also write exact-noise CSVs + manifest_detections.json
  double f_number = 4.0;              // focal ratio N: aperture diameter = f / N
  double quantum_efficiency = 0.5;    // mean QE over the band (electrons per photon)
  double optics_transmission = 0.8;   // lens + filter throughput
  // Photons per second per cm^2 of aperture from a V = 0 star in the sensor's band
  // (~1000 photons/s/cm^2/A in V times ~1000 A effective width; a documented round figure).
  double zero_point_photons_per_s_cm2 = 1.0e6;
  double fwhm_px = 2.0;               // PSF FWHM (px)
  double sky_mag_per_arcsec2 = 21.0;  // sky surface brightness (V mag per arcsec^2)
  double dark_current_e_per_s = 20.0; // mean dark current (e/s per pixel)
  double read_noise_e = 8.0;          // read noise (e, 1 sigma per pixel)
  double gain_e_per_adu = 0.25;       // conversion gain (e/ADU): full well ~ 60000 ADU
  double bias_adu = 400.0;            // output offset (ADU)
  double full_well_e = 15000.0;       // pixel charge capacity (e)
  double hot_pixel_fraction = 1e-4;   // fraction of hot pixels
  double hot_pixel_e_per_s = 3000.0;  // extra dark current of a hot pixel (e/s)
  int bits = 16;                      // ADC depth: 16, or 8 (codes 0..255, SATURATE 255; still
                                      // written as 16-bit FITS)
  // Exact-noise detections keep the stars whose optimal SNR (flux over its bound) reaches
  // this: the detector's default min_snr, so both sets hold the stars a detector can find.
  double exact_min_snr = 6.0;
  bool IsValid(std::string* error) const;
};

// Signal of a star of magnitude v_mag collected over the exposure (e).
double StarSignalE(double v_mag, double focal_length_mm, double exposure_s, const ImageSeriesOptions& options);

// Sky background per pixel over the exposure (e): the surface brightness times the pixel's
// solid angle (pixel_pitch / f)^2.
double SkySignalPerPixelE(double pixel_pitch_um, double focal_length_mm, double exposure_s,
                          const ImageSeriesOptions& options);

// Renderer settings of one frame of the simulation (sensor size, PSF, noise, seed).
image::RenderOptions FrameRenderOptions(const SimulationOptions& simulation, uint64_t frame_seed);

// Cramer-Rao bound of a star's PSF fit: position (px, 1 sigma per axis) and flux (e).
struct StarBound {
  double sigma_x_px = 0, sigma_y_px = 0, sigma_flux_e = 0;
};

// Cramer-Rao bound of the centre of a pixel-integrated Gaussian
// star of flux_e at (x_px, y_px) rendered with `render`, all five PSF-fit parameters (x, y,
// flux, local background, PSF width) free; noise = Poisson charge + read noise + ADU
// quantisation; pixels whose expected charge reaches the full well are left out, as the
// detector's fit does.
StarBound CentroidCrb(double x_px, double y_px, double flux_e, const image::RenderOptions& render);

// Renders `frame`, writes <out_dir>/frames/<id>.fits (DATE-OBS at the exposure start, EXPTIME,
// GAIN, ...) and points spec->image_path at it; with options.images.also_detections also
// writes frames/<id>.csv and appends its FrameSpec (detections_path) to exact_frames.
void WriteFrameImage(const SimulationOptions& options, const SimulatedFrame& frame, int frame_index,
                     const std::string& out_dir, series::FrameSpec* spec,
                     std::vector<series::FrameSpec>* exact_frames);

// Writes <out_dir>/manifest_detections.json: `manifest` with the exact-noise frames.
void WriteExactDetectionsManifest(const series::Manifest& manifest,
                                  const std::vector<series::FrameSpec>& exact_frames,
                                  const std::string& out_dir);

}  // namespace starcal::sim
