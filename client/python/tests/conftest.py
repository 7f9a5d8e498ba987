"""Fixtures: a real loopmapd (auth on) on a fresh database in a temporary
directory, listening on a free loopback port, and a simulated keyframe log
written by the real `loopmap simulate`."""
import os
import re
import signal
import subprocess
import time

import pytest

import grpc
from loopmap import MapClient


def binary(name):
    path = os.path.join(os.environ.get("LOOPMAP_BIN_DIR", ""), name)
    if not os.access(path, os.X_OK):
        raise RuntimeError(f"no {name} in LOOPMAP_BIN_DIR ({path}); run through ctest")
    return path


class Server:
    def __init__(self, directory, http=False, flags=()):
        self.db = os.path.join(directory, "map.db")
        self.admin_token_file = self.db + ".admin-token"
        self._out = open(os.path.join(directory, "loopmapd.out"), "w+", encoding="utf-8")
        self._process = subprocess.Popen(
            [binary("loopmapd"), "--db", self.db, "--listen", "127.0.0.1:0"] +
            (["--http", "127.0.0.1:0"] if http else []) + list(flags),
            stdout=self._out, stderr=subprocess.STDOUT)
        self.address = self._wait_for_port(r"loopmapd listening on (\S+:\d+) ")
        self.http = self._wait_for_port(r"loopmapd http on (\S+:\d+) ") if http else None
        self._wait_until_answering()

    def _wait_for_port(self, pattern):
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            self._out.seek(0)
            found = re.search(pattern, self._out.read())
            if found:
                return found.group(1)
            if self._process.poll() is not None:
                break
            time.sleep(0.05)
        self._out.seek(0)
        raise RuntimeError("loopmapd did not start: " + self._out.read())

    def _wait_until_answering(self):
        deadline = time.monotonic() + 30
        with MapClient(self.address, token_file=self.admin_token_file) as client:
            while True:
                try:
                    client.list_maps()
                    return
                except grpc.RpcError:
                    if time.monotonic() > deadline:
                        raise
                    time.sleep(0.05)

    def stop(self):
        self._process.send_signal(signal.SIGTERM)
        self._process.wait(timeout=30)
        self._out.close()


@pytest.fixture
def server(tmp_path):
    running = Server(str(tmp_path))
    yield running
    running.stop()


@pytest.fixture
def http_server(tmp_path):
    # Robot proposals scored below 0.5 are pending (the approval's test).
    running = Server(str(tmp_path), http=True, flags=["--proposed-uncertain-below-score", "0.5"])
    yield running
    running.stop()


@pytest.fixture(scope="session")
def simulated_log(tmp_path_factory):
    directory = str(tmp_path_factory.mktemp("log") / "loop")
    subprocess.run([binary("loopmap"), "simulate", "--out", directory, "--world", "loop",
                    "--seed", "1"], check=True, capture_output=True)
    return directory
