#pragma once
// Image readout parity (SPEC section 3), shared by the manifest and the identification.

namespace starcal {

// kNormal: camera X = +(x - cx) * pitch; kFlipped: the column axis is mirrored,
// camera X = -(x - cx) * pitch (Y unchanged); kAuto: unknown, identification tries both.
enum class Parity { kNormal, kFlipped, kAuto };

// The manifest's name of a parity: "normal", "flipped", "auto".
inline const char* ParityName(Parity parity) {
  switch (parity) {
    case Parity::kNormal: return "normal";
    case Parity::kFlipped: return "flipped";
    case Parity::kAuto: return "auto";
  }
  return "auto";
}

}  // namespace starcal
