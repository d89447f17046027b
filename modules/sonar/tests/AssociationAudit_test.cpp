#include "amm/sonar/AssociationAudit.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "amm/filter/ParticleFilter.h"
#include "CircleMission.h"

using namespace amm;
using namespace amm::sonar;

TEST(TrueTrack, InterpolatesPositionAndTheShorterWayRoundInHeading)
{
    const TrueTrack tr({0, 1, 2}, {{0, 0, 3.0}, {2, 4, -3.0}, {2, 6, 0}});
    const auto p = tr.at(0.5);
    ASSERT_TRUE(p);
    EXPECT_NEAR(p->x, 1, 1e-12);
    EXPECT_NEAR(p->y, 2, 1e-12);
    // 3 rad to −3 rad is 0.28 rad through ±π, not 6 rad through 0.
    EXPECT_NEAR(std::abs(p->yaw), motion::wrapToPi(3.0 + 0.5 * (2 * kPi - 6.0)), 1e-12);
    EXPECT_NEAR(tr.at(2)->y, 6, 1e-12);
    EXPECT_FALSE(tr.at(-0.1));
    EXPECT_FALSE(tr.at(2.1));
    EXPECT_THROW(TrueTrack({0, 0}, {{}, {}}), std::invalid_argument);
    EXPECT_THROW(TrueTrack({0, 1}, {{}}), std::invalid_argument);
}

namespace
{
DynamicLandmarkMap::Event event(size_t step, double t, double y, int created = -1, std::vector<int> associated = {},
                                std::vector<std::pair<double, int>> candidates = {},
                                std::vector<std::pair<double, int>> gated = {})
{
    DynamicLandmarkMap::Event e;
    e.step = step, e.t = t, e.y_m = y, e.created = created;
    e.associated = std::move(associated);
    e.candidates = std::move(candidates);
    e.gated = std::move(gated);
    return e;
}
}  // namespace

TEST(AssociationAudit, JudgesEachOutcomeAgainstTheTruePositions)
{
    // Eastwards along y = 0 at 1 m/s from t = 0 to 100, then westwards back along y = 10.
    const TrueTrack tr({0, 100, 101, 201}, {{0, 0, 0}, {100, 0, 0}, {100, 10, kPi}, {0, 10, kPi}});
    LandmarkConfig cfg;  // min_age_steps 10, max_look_angle_deg 60
    AssociationAudit a(tr, cfg, 1.5);
    // Step 1, t = 10: a port keypoint 5 m to the left of the track (north): true (10, 5), looking north.
    a.observe(event(1, 10, 5, 0));
    // Step 2, t = 20: a starboard keypoint: (20, −5), looking south.
    a.observe(event(2, 20, -5, 1));
    // Step 30, t = 10.5: seabed point (10.5, 5) seen again from the same side, associated with 0: right.
    a.observe(event(30, 10.5, 5, -1, {0}));
    // Step 31: (20, 5) associated with 0, 10 m from it: wrong.
    a.observe(event(31, 20, 5, -1, {0}));
    // Step 32: a mixture holding 0 for (10, 5.5): soft right; one holding only 1: soft wrong.
    a.observe(event(32, 10, 5.5, -1, {0, 1}));
    a.observe(event(32, 10, 5.5, -1, {1}));  // unique, wrong
    a.observe(event(33, 10, 5.5, -1, {1, 1}));
    // Step 34: (10, 5) not associated while landmark 0 was a candidate: the descriptor missed it.
    a.observe(event(34, 10, 5, -1, {}, {{400, 0}}));
    // Step 35: the same without the candidate: outside the position gate. The
    // map's gate refused landmark 0 at 2 m (within gate_m = 6: the gate in
    // standard deviations did), then at 8 m (beyond gate_m), then not at all.
    a.observe(event(35, 10, 5, -1, {}, {}, {{2.0, 0}}));
    a.observe(event(35, 10, 5, -1, {}, {}, {{8.0, 0}}));
    a.observe(event(35, 10, 5, -1, {}, {}));
    // Step 36, t = 190 on the way back along y = 10 heading west: starboard is
    // north, port (y > 0) south. Port y = 5 is (11, 5), 1 m from landmark 0
    // but seen looking south: not the same side, so not missed.
    a.observe(event(36, 190, 5, 2));
    // Step 37, starboard y = −5 on the way back: (11, 15), nothing there.
    a.observe(event(37, 190, -5));
    // Step 38: a keypoint at (11, 5) seen looking south again: landmark 2 is only 2 steps old.
    a.observe(event(38, 190, 5));
    // Outside the track's times: not judged, and neither is a later association
    // with the landmark made from such a keypoint.
    a.observe(event(39, 500, 5, 3));
    a.observe(event(40, 10, 5, -1, {3}));

    const AuditCounts n = a.total();
    EXPECT_EQ(n.keypoints, 14u);
    EXPECT_EQ(n.right, 1u);
    EXPECT_EQ(n.wrong, 2u);
    EXPECT_EQ(n.soft_right, 1u);
    EXPECT_EQ(n.soft_wrong, 1u);
    EXPECT_EQ(n.missed_descriptor, 1u);
    EXPECT_EQ(n.missed_gate, 3u);
    EXPECT_EQ(n.missed_gate_sigma_only, 1u);
    EXPECT_EQ(n.unseen, 5u);  // the two new landmarks, both keypoints of the way back, the young twin
    EXPECT_EQ(a.untimed(), 2u);
    ASSERT_EQ(a.perStep().size(), 40u);
    EXPECT_EQ(a.perStep()[34].missed_gate, 3u);
    EXPECT_EQ(a.perStep()[29].right, 1u);
    EXPECT_EQ(a.perStep()[30].wrong, 1u);
    ASSERT_EQ(a.uniqueDistances().size(), 3u);  // steps 30, 31 and the second of 32
    EXPECT_NEAR(a.uniqueDistances()[0], 0.5, 1e-9);
    EXPECT_NEAR(a.uniqueDistances()[1], std::hypot(10, 0), 1e-9);
    EXPECT_THROW(AssociationAudit(tr, cfg, 0), std::invalid_argument);
}

TEST(AssociationAudit, AnAccurateDvlOnTheCircleAssociatesRightAndAShiftedTruthSaysSo)
{
    // The filter on the sonar circle with an almost perfect DVL: the map's
    // associations are the same seabed points. Against a true track moved by
    // 5 m after step 90 the same associations are judged wrong, and keypoints
    // there miss the landmarks of the first lap.
    const int steps = 150;
    const auto r = test::circleMission(1, steps, 0.001, 1e-5);
    const TrueTrack track = TrueTrack::ofSimulation(r);
    ASSERT_FALSE(track.empty());
    EXPECT_NEAR(track.at(r.dataset.steps[0].t)->x, r.truth[1].x, 1e-9);
    auto shifted = r;
    for (size_t k = 90; k < shifted.truth.size(); ++k) shifted.truth[k].x += 5;
    const auto run = [&](const TrueTrack& truth) {
        const auto fc = test::startAtTheTruth(r, 300);
        filter::ParticleFilter<motion::VelocityModel> pf(fc, r.true_params[0], 1);
        pf.initialize();
        LandmarkConfig lc;
        DynamicLandmarkMap lm(lc, std::make_shared<FeatureCache>(ProcessingParams{}));
        AssociationAudit audit(truth, lc);
        audit.attach(lm);
        const auto u = data::velocityControls(r.dataset);
        for (int k = 1; k <= steps; ++k)
        {
            lm.setObservation(r.dataset.steps[k - 1].t, u[k - 1], r.dataset.steps[k - 1].other);
            pf.step(u[k - 1], {&lm});
        }
        EXPECT_EQ(audit.total().keypoints, lm.keypoints());
        auto d = audit.uniqueDistances();
        std::sort(d.begin(), d.end());
        if (!d.empty())
            std::printf("unique associations: %zu, true distance median %.2f m, 90 %% %.2f m, largest %.2f m\n",
                        d.size(), d[d.size() / 2], d[d.size() * 9 / 10], d.back());
        return audit.total();
    };
    const AuditCounts ok = run(track);
    std::printf("true track: %zu right, %zu wrong, %zu soft, %zu missed (descriptor), %zu missed (gate), %zu unseen\n",
                ok.right, ok.wrong, ok.soft_right + ok.soft_wrong, ok.missed_descriptor, ok.missed_gate, ok.unseen);
    EXPECT_GT(ok.right, 20u);
    EXPECT_LT(ok.wrong * 10, ok.right);
    // On the true track every landmark missed by the gate was within gate_m of the prediction.
    EXPECT_EQ(ok.missed_gate_sigma_only, ok.missed_gate);
    const AuditCounts off = run(TrueTrack::ofSimulation(shifted));
    std::printf("shifted track: %zu right, %zu wrong, %zu missed (gate)\n", off.right, off.wrong, off.missed_gate);
    EXPECT_GT(off.wrong, 2 * ok.wrong + 10);
    EXPECT_LT(off.right, ok.right / 2);
}
