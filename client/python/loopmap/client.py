"""A small wrapper over loopmapd's gRPC services for Python robot stacks.

Tokens: `token=`, else `token_file=` (its first line), else $LOOPMAP_TOKEN;
no token sends no authorization metadata (a --no-auth server). TLS when
`tls_ca=` names the PEM of the CA that signed the server's certificate.
Errors are grpc.RpcError with the server's status code and message
(UNAUTHENTICATED, PERMISSION_DENIED, INVALID_ARGUMENT naming the field, ...).
"""
import csv
import os
import threading
import queue

import grpc

from loopmap.v1 import map_service_pb2 as pb
from loopmap.v1 import map_service_pb2_grpc as pb_grpc

_MAX_MESSAGE = 64 << 20
_LOG_HEADER = ["seq", "stamp", "odom_x", "odom_y", "odom_theta", "image", "depth",
               "scan", "gt_x", "gt_y", "gt_theta"]


def _read_token(token, token_file):
    if token:
        return token
    if token_file:
        with open(token_file, encoding="utf-8") as f:
            line = f.readline().strip()
        if not line:
            raise ValueError(f"token_file: {token_file} holds no token")
        return line
    return os.environ.get("LOOPMAP_TOKEN", "")


def read_keyframe_log(directory, map_name, robot_id="robot", panoramic=True):
    """Yields one pb.Keyframe per row of DIRECTORY/keyframes.csv.

    The format is client/keyframe_log.h's: images as stored (PNG/JPEG bytes),
    depth and scan files as one line of numbers.
    """
    path = os.path.join(directory, "keyframes.csv")
    with open(path, newline="", encoding="utf-8") as f:
        reader = csv.reader(f)
        header = next(reader, None)
        if header != _LOG_HEADER:
            raise ValueError(f"{path}: header must be {','.join(_LOG_HEADER)}")
        for line, row in enumerate(reader, start=2):
            if len(row) != len(_LOG_HEADER):
                raise ValueError(f"{path}:{line}: {len(row)} fields, want {len(_LOG_HEADER)}")
            keyframe = pb.Keyframe(map=map_name, robot_id=robot_id, seq=int(row[0]),
                                   stamp=float(row[1]))
            keyframe.odometry.x, keyframe.odometry.y, keyframe.odometry.theta = (
                float(row[2]), float(row[3]), float(row[4]))
            if row[5]:
                with open(os.path.join(directory, row[5]), "rb") as image:
                    keyframe.image = image.read()
                keyframe.panoramic = panoramic
            if row[6]:
                with open(os.path.join(directory, row[6]), encoding="utf-8") as depth:
                    keyframe.depth.extend(float(v) for v in depth.read().split())
            if row[7]:
                with open(os.path.join(directory, row[7]), encoding="utf-8") as scan:
                    values = [float(v) for v in scan.read().split()]
                keyframe.scan.angle_min, keyframe.scan.angle_increment = values[0], values[1]
                keyframe.scan.ranges.extend(values[2:])
            yield keyframe


class MapClient:
    """One channel to loopmapd; safe to use from several threads."""

    def __init__(self, address, token=None, token_file=None, tls_ca=None):
        options = [("grpc.max_receive_message_length", _MAX_MESSAGE),
                   ("grpc.max_send_message_length", _MAX_MESSAGE)]
        if tls_ca:
            with open(tls_ca, "rb") as f:
                credentials = grpc.ssl_channel_credentials(root_certificates=f.read())
            self._channel = grpc.secure_channel(address, credentials, options=options)
        else:
            self._channel = grpc.insecure_channel(address, options=options)
        secret = _read_token(token, token_file)
        self._metadata = (("authorization", "Bearer " + secret),) if secret else ()
        self._maps = pb_grpc.MapServiceStub(self._channel)
        self._tokens = pb_grpc.TokenServiceStub(self._channel)

    def close(self):
        self._channel.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # Maps and what they hold.
    def create_map(self, name):
        return self._maps.CreateMap(pb.CreateMapRequest(name=name), metadata=self._metadata).map

    def list_maps(self):
        return list(self._maps.ListMaps(pb.ListMapsRequest(), metadata=self._metadata).maps)

    def graph(self, map_name, version=0):
        """(version, nodes, edges) of the head or of `version`, all pages."""
        nodes, edges, at = [], [], 0
        for chunk in self._maps.GetGraph(pb.GetGraphRequest(map=map_name, version=version),
                                         metadata=self._metadata):
            at = chunk.version
            nodes.extend(chunk.nodes)
            edges.extend(chunk.edges)
        return at, nodes, edges

    def closures(self, map_name):
        return list(self._maps.ListClosures(pb.ListClosuresRequest(map=map_name),
                                            metadata=self._metadata).closures)

    def closure(self, map_name, closure_id):
        return self._maps.GetClosure(pb.GetClosureRequest(map=map_name, closure_id=closure_id),
                                     metadata=self._metadata)

    def versions(self, map_name):
        return list(self._maps.ListVersions(pb.ListVersionsRequest(map=map_name),
                                            metadata=self._metadata).versions)

    def navigation(self, map_name, robot_id):
        return self._maps.GetNavigationTarget(
            pb.GetNavigationTargetRequest(map=map_name, robot_id=robot_id),
            metadata=self._metadata).navigation

    def rollback(self, map_name, closure_id, dry_run=False, reason=""):
        return self._maps.Rollback(pb.RollbackRequest(map=map_name, closure_id=closure_id,
                                                      dry_run=dry_run, reason=reason),
                                   metadata=self._metadata)

    def approve(self, map_name, closure_id, dry_run=False, reason=""):
        """Accepts a pending closure; later replays keep it."""
        return self._maps.ApproveClosure(
            pb.ApproveClosureRequest(map=map_name, closure_id=closure_id, dry_run=dry_run,
                                     reason=reason),
            metadata=self._metadata)

    # Streaming.
    def stream(self, keyframes, max_in_flight=256):
        """Streams `keyframes` (an iterable of pb.Keyframe); yields each ack in order.

        At most `max_in_flight` keyframes are unacked at a time. An ack means
        the keyframe is durable; a bad keyframe ends the stream with an
        RpcError naming the field, after the acks already yielded.
        """
        window = threading.Semaphore(max_in_flight)
        done = object()
        outbox = queue.Queue()

        def produce():
            try:
                for keyframe in keyframes:
                    window.acquire()
                    outbox.put(keyframe)
            finally:
                outbox.put(done)

        def requests():
            while (item := outbox.get()) is not done:
                yield item

        producer = threading.Thread(target=produce, daemon=True)
        producer.start()
        for ack in self._maps.StreamKeyframes(requests(), metadata=self._metadata):
            window.release()
            yield ack

    def stream_log(self, directory, map_name, robot_id="robot"):
        """Streams a keyframe log directory into `map_name`; returns the acks."""
        return list(self.stream(read_keyframe_log(directory, map_name, robot_id)))

    # Tokens (an unscoped admin token).
    def create_token(self, name, role, map_name="", expires_in_s=0):
        """Returns (TokenInfo, secret); the secret is shown only here."""
        response = self._tokens.CreateToken(
            pb.CreateTokenRequest(name=name, role=role, map=map_name, expires_in_s=expires_in_s),
            metadata=self._metadata)
        return response.token, response.secret

    def list_tokens(self):
        return list(self._tokens.ListTokens(pb.ListTokensRequest(),
                                            metadata=self._metadata).tokens)

    def revoke_token(self, name):
        return self._tokens.RevokeToken(pb.RevokeTokenRequest(name=name),
                                        metadata=self._metadata).token
