#pragma once
// Verification of a guided match (guided_match.h): the chance that its matches arose by
// accident. A pointing hint far from the truth gives the guided match catalogue stars of
// another part of the sky; its coarse vote and iterative matching may still pair enough of
// them with detections to pass min_matches. The same test as lost-in-space's (lis_verify.h):
//   under the null hypothesis the N detections fall at random on the sensor of area A; each
//   lands within the final tolerance r of one of the M catalogue stars predicted on the sensor
//   with p = M pi r^2 / A; P(at least n matches) is the binomial upper tail, multiplied by the
//   number of hypotheses the coarse vote tried (focal scales x roll offsets x translations
//   distinct at r within the pointing margin).
#include <vector>

#include "starcal/camera/camera_model.h"
#include "starcal/detect/detection.h"
#include "starcal/identify/guided_match.h"
#include "starcal/identify/observations.h"

namespace starcal::identify {

// False-match probability of the identified `frame` (its attitude and focal length), with the
// camera and options the guided match ran with; 1 when the frame is not identified.
double GuidedMatchFalseMatchProbability(const IdentifiedFrame& frame,
                                        const std::vector<detect::Detection>& detections,
                                        const std::vector<CandidateStar>& candidates,
                                        const camera::CameraModel& camera, const GuidedMatchOptions& options);

}  // namespace starcal::identify
