"""One reinforcement run without a document (fabkernel_freecad.shell_ribs_pipeline), headless."""

from __future__ import annotations

import dataclasses
import math
from unittest import mock

import numpy as np
from shell_ribs_case import SHELF, SHELL_THICKNESS, VOLUME_TOLERANCE, ShellRibsCase

from kernel.reinforcement.pictures import colour_ramp

from fabkernel_freecad import shell_ribs_feature
from fabkernel_freecad.shell_ribs_feature import add_shell_ribs, inputs_of
from fabkernel_freecad.shell_ribs_inputs import ShellRibsInputs
from fabkernel_freecad.shell_ribs_pipeline import NETWORK_GAP_SHARE, PROGRESS_TOTAL, network_strips, reinforce_shell


class ComputedResultTest(ShellRibsCase):
    def test_a_computed_result_is_added_up_to_date_with_its_progress_and_colours(self):
        source, _ = self.add_shelf_mesh()
        inputs = ShellRibsInputs(source=source, shell_thickness=SHELL_THICKNESS, support_plane_tolerance=1e-4,
                                 support_plane_points=((0, 0, 0), (SHELF[0], 0, 0)), support_plane_normals=((1, 0, 0), (1, 0, 0)))
        reports = []
        result = reinforce_shell(inputs, progress=lambda done, total, message: reports.append((done, total, message)))
        self.assertEqual({total for _, total, _ in reports}, {PROGRESS_TOTAL})
        done = [value for value, _, _ in reports]
        self.assertEqual(done, sorted(done))
        self.assertEqual((done[0], done[-1]), (0, PROGRESS_TOTAL))
        self.assertTrue(any(message.startswith("cells") for _, _, message in reports))
        before = len(self.doc.Objects)
        with mock.patch.object(shell_ribs_feature, "reinforce_shell", side_effect=AssertionError("the kernel ran again")):
            ribs, network = add_shell_ribs(self.doc, result)
            self.doc.recompute()
        self.assertEqual(len(self.doc.Objects), before + 2)
        self.assert_up_to_date(ribs, network)
        self.assertEqual(inputs_of(ribs), inputs)
        self.assertAlmostEqual(ribs.Shape.Volume / result.solid.volume, 1.0, delta=VOLUME_TOLERANCE)
        vertices, _, colours = result.network
        # Each cap lies flat just above its rib's top, h_s + its block's thickness + the gap; the ribs at h_max are red.
        gap = NETWORK_GAP_SHARE * 4.0
        cap_thickness = vertices[:, 2].reshape(-1, 4) - (SHELL_THICKNESS + gap)
        self.assertLessEqual(float(np.ptp(cap_thickness, axis=1).max()), 1e-9)
        cap_thickness = cap_thickness[:, 0]
        self.assertTrue(np.isclose(cap_thickness[:, None], result.design.thickness.ravel()[None, :], atol=1e-9)
                        .any(axis=1).all())
        self.assertLessEqual(vertices[:, 2].max(), ribs.Shape.BoundBox.ZMax + gap + 1e-9)
        tallest = np.isclose(cap_thickness, 4.0, atol=1e-9)
        self.assertTrue(tallest.any())
        np.testing.assert_allclose(colours[: len(cap_thickness)][tallest],
                                   np.tile(colour_ramp(np.array([1.0])), (int(tallest.sum()), 1)), atol=1e-12)
        self.assertEqual(len(network.FaceColors), network.Mesh.CountFacets)
        np.testing.assert_allclose(np.array(network.FaceColors)[:, :3], colours, atol=1e-6)
        self.assertTrue(math.isfinite(ribs.Seconds) and ribs.Seconds > 0)
        # Thicknesses from 1 to 4 mm = h_max: the thinnest block is the blue end of the ramp, the thickest the red one.
        varied = np.linspace(1.0, 4.0, result.design.thickness.size).reshape(result.design.thickness.shape)
        design = dataclasses.replace(result.design, thickness=varied)
        _, _, colours = network_strips(dataclasses.replace(result.reinforcement, design=design))
        for end in colour_ramp(np.array([0.0, 1.0])):
            self.assertTrue(np.isclose(colours, end, atol=1e-6).all(axis=1).any(), end)
