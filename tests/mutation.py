#!/usr/bin/env python3
"""Mutation check (CTest label mutation, opt-in: -DMILLVIZ_MUTATION_TESTS=ON; docs/testing.md "Mutation
check"): each fault below is applied to a scratch copy of the tracked sources, which is built (Release,
millviz and the unit tests), and the tests that guard that code must then fail. A fault that every
guarding test survives means a test that cannot fail: the script then fails, naming it. The sources
themselves are never touched.

Usage: mutation.py <source root> <scratch folder> [fault name ...]   (default: every fault)"""
import os
import shutil
import subprocess
import sys

# (name, file, exact text replaced once, replacement, ctest -R regex of the guarding tests)
FAULTS = [
    ("coriolis_sign", "sim/kinematics.cpp", "const Eigen::Matrix3d B = -2.0 * W;", "const Eigen::Matrix3d B = 2.0 * W;",
     "Kinematics|Frames"),
    ("window_off_by_one", "sim/replay.cpp", "return tau >= tau_open && tau <= tau_close;",
     "return t_of(c - 1) - t_of(si) >= tau_open && tau <= tau_close;", "Replay"),  # the window opens a step late
    ("quantile_index", "util/stats.h", "  const double h = (static_cast<double>(v.size()) - 1) * p;\n  const auto lo = static_cast<std::size_t>(std::floor(h));\n  const std::size_t hi",
     "  const double h = static_cast<double>(v.size()) * p;\n  const auto lo = std::min(v.size() - 1, static_cast<std::size_t>(std::floor(h)));\n  const std::size_t hi",
     "cli_ensemble"),
    ("dropped_output", "runs/pipeline.cpp", "if (scene.energy_balance) folder.write(run_files::kEnergy,",
     "if (false) folder.write(run_files::kEnergy,", "vtk_snapshots"),
    ("skipped_candidate", "sim/observers.cpp", "      now_[w].push_back(i);\n", "      if (i == 0) continue;\n      now_[w].push_back(i);\n",
     "Ignition"),
    ("main_impact_rebounds", "validation/measures.cpp", "if (!is_main_impact(im, t_from_s, v_min_m_s) || im.wall == last) continue;",
     "if (!is_main_impact(im, t_from_s, v_min_m_s)) continue;", "Claims"),
]


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    src, tmp, only = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2]), set(sys.argv[3:])
    os.makedirs(tmp, exist_ok=True)
    jobs = str(os.cpu_count() or 1)
    survived, missing = [], []
    for name, path, old, new, tests in FAULTS:
        if only and name not in only:
            continue
        work = os.path.join(tmp, name)
        shutil.rmtree(work, ignore_errors=True)
        files = subprocess.check_output(["git", "-C", src, "ls-files"], text=True).split("\n")  # as they are now
        for f in filter(None, files):  # a copy of the tracked sources (no build folders, no outputs)
            os.makedirs(os.path.dirname(os.path.join(work, f)) or work, exist_ok=True)
            if os.path.isfile(os.path.join(src, f)):
                shutil.copy2(os.path.join(src, f), os.path.join(work, f))
        target = os.path.join(work, path)
        text = open(target).read()
        if text.count(old) != 1:
            print(f"FAIL: {name}: the fault's text is not in {path} once (update this script)")
            missing.append(name)
            continue
        open(target, "w").write(text.replace(old, new))
        print(f"== {name}: {path}; building", flush=True)
        log = open(os.path.join(work, "build.log"), "w")
        b = os.path.join(work, "build")
        ok = subprocess.run(["cmake", "-S", work, "-B", b, "-DCMAKE_BUILD_TYPE=Release"], stdout=log, stderr=log).returncode == 0 and \
            subprocess.run(["cmake", "--build", b, "-j", jobs, "--target", "millviz", "millviz_unit_tests"], stdout=log, stderr=log).returncode == 0
        if not ok:  # a fault must compile, or it tests the compiler, not the tests
            print(f"FAIL: {name}: the faulty copy does not build (see {work}/build.log); fix the fault")
            missing.append(name)
            continue
        r = subprocess.run(["ctest", "--test-dir", b, "-R", tests, "-j", jobs], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        failed = [l.strip() for l in r.stdout.splitlines() if "***Failed" in l]  # one line per failed test
        ran = [l for l in r.stdout.splitlines() if " Test #" in l]
        if r.returncode == 0:
            print(f"FAIL: {name} survived: the {len(ran)} tests matching '{tests}' passed with the fault")
            survived.append(name)
        else:
            print(f"caught: {name}: {len(failed)} of the {len(ran)} tests matching '{tests}' fail")
            for l in failed[:3]:
                print("    " + l)
        shutil.rmtree(b, ignore_errors=True)
    bad = survived + missing
    print("every fault was caught" if not bad else f"{len(bad)} fault(s) not caught: {', '.join(bad)}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
