"""loopmap: the Python client of loopmapd.

    from loopmap import MapClient
    client = MapClient("127.0.0.1:50051", token_file="map.db.admin-token")

The gRPC stubs (loopmap.v1.map_service_pb2 and _pb2_grpc) are generated at
build time from proto/ by Debian's protoc and grpc_python_plugin into
build/python/loopmap/, beside a copy of this package.
"""
from loopmap.client import MapClient, read_keyframe_log

__all__ = ["MapClient", "read_keyframe_log"]
