#pragma once
// The two silhouette lines of one part in a side camera (paper 000: B's L_ib4, L_ib5 and A's
// L_ia4, L_ia5) measured as a pair. Each line alone carries its own angle error, and eq (15)
// extrapolates the lines hundreds of px (from B's levers, or from the little of A the camera
// shows, to the row of A's top face), so a 0.1 deg error moves a line's u there by a pixel or
// more. A silhouette made of two lever corners (a small step where one takes over from the
// other) throws a lone line's angle about from frame to frame. Both lines belong to one rigid
// part, so they turn together: the pair keeps the angle between them that the prediction has (the
// perspective convergence of the two generators) and takes one common turn, the mean of the two
// lines' turns from their predictions. Each line turns about the middle of its measured segment,
// where its position is best known. The pair's mean angle, which the coarse orientation (eq 7)
// uses, is unchanged. (Weighting the mean by each fit's residual and length was tried on the
// bench: the worse of A's two silhouettes in C2, 0.16 deg off against 0.03, fitted the better,
// so the plain mean it is.)
#include "assembly/paper000_features.h"

namespace loupe::assembly {

// Turns the found lines of `first` and `second` as above. Lines not found are left alone (and a
// pair with one line missing is not changed). Returns the common turn from the predictions (rad)
// when both were found.
std::optional<double> fit_as_pair(MeasuredLine& first, MeasuredLine& second);

// Every pair among `measured`: for each side camera "Ci", A's L_ia4, L_ia5 and B's L_ib4, L_ib5.
// B's tip line L_ib_tip takes the turn of B's pair too, about the middle of its segment. It is
// measured on a short piece of the left lever's bottom face (about a fifth of B's width) and its
// corner with L_ib5 lies about four such lengths away, so its own angle, which varies by about
// 1.5 deg between frames, moved that corner by 10-18 px in the Jacobian run; the sides, 2.7 mm
// long, know the turn far better.
void fit_silhouette_pairs(std::vector<MeasuredLine>& measured, const std::vector<std::string>& side_cameras);

}  // namespace loupe::assembly
