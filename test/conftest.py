# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""Shared fixtures: MAVLink client links to the loopback test peers."""

import pytest


@pytest.fixture
def mavlink_client():
    """
    Return ``open_to(port_or_peer)``: a pymavlink GCS link to ``udpout:127.0.0.1:port``.

    Every link opened is closed at the end of the test.
    """
    from agwo_planner.mavlink import uploader      # pymavlink only for the tests using it

    opened = []

    def open_to(peer):
        port = peer if isinstance(peer, int) else peer.port
        conn = uploader.connect(f'udpout:127.0.0.1:{port}')
        opened.append(conn)
        return conn

    yield open_to
    for conn in opened:
        conn.close()
