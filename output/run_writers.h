// Writers of the run folder's files (docs/outputs.md): each returns the file's text; the header
// names every column and its unit. File names are in run_folder.h.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "alpha_cum.h"
#include "observers.h"
#include "reaction.h"
#include "scene.h"
#include "trajectory.h"

namespace millviz {

std::string impacts_csv(const std::vector<Impact>& impacts, double t_last_s);  // impacts closed by t_last_s
std::string energy_csv(const std::vector<IndicatorRow>& rows, long last_step, double dt_s);
// compactness.csv: t_s, near_wall_fraction [-], x_extent90_m [m] (observers.h Compactness), every 0.1 ms.
std::string compactness_csv(const std::vector<IndicatorRow>& rows, long last_step, double dt_s);
std::string histograms_csv(const std::vector<Histogram>& h, int particle_count);
std::string alpha_cum_csv(const AlphaCumCurve& c);
std::string ignition_csv(const ReactionResult& r);
// Legacy VTK PolyData of the powder and the ball (ParaView, OVITO): point data id, kind (0 particle,
// 1 ball), radius [m], optional alpha, velocity [m/s].
std::string vtk_snapshot(const Scene& scene, const SnapshotRecord& snap, const std::vector<double>* alpha = nullptr);
// The same snapshot as VTK XML PolyData (ASCII), the format ParaView's .pvd reader takes (its collection
// reader has no legacy .vtk reader): the same points and point data as vtk_snapshot.
std::string vtp_snapshot(const Scene& scene, const SnapshotRecord& snap, const std::vector<double>* alpha = nullptr);
// A ParaView collection (.pvd) of the snapshots: one DataSet per (simulated time [s], file relative to the
// .pvd), in time order, so that ParaView's time slider shows the simulated time in seconds.
std::string pvd_collection(const std::vector<std::pair<double, std::string>>& time_file);

}  // namespace millviz
