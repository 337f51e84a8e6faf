#pragma once
// Constants of the Gaussian PSF shared by the detector's files (one definition for the unity build).
namespace starcal::detect {

inline constexpr double kInvSqrt2 = 0.70710678118654752;    // 1 / sqrt(2)
inline constexpr double kInvSqrt2Pi = 0.39894228040143268;  // 1 / sqrt(2 pi)
inline constexpr double kFwhmPerSigma = 2.3548200450309493;  // 2 sqrt(2 ln 2): FWHM of a unit-sigma Gaussian

}  // namespace starcal::detect
