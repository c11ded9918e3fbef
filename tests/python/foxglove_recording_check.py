"""Reads an `ambit run --record` file with the official MCAP reader (`mcap`) and decodes
every message: the well-known channels with the official Foxglove schema classes
(`foxglove-schemas-protobuf`), the Ambit channels as JSON. Prints one JSON object:
per topic its schema, encoding and message count, and a few decoded numbers.

Usage: foxglove_recording_check.py FILE
"""

import json
import sys

from mcap.reader import make_reader
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.PoseInFrame_pb2 import PoseInFrame
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate

CLASSES = {
    "foxglove.FrameTransforms": FrameTransforms,
    "foxglove.SceneUpdate": SceneUpdate,
    "foxglove.PoseInFrame": PoseInFrame,
}


def main(path):
    topics = {}
    link_msgs, kinect_msgs, skeleton_spheres, truth_xy = 0, 0, 0, []
    with open(path, "rb") as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages(log_time_order=True):
            t = topics.setdefault(channel.topic, {
                "schema": schema.name if schema else None,
                "encoding": channel.message_encoding,
                "schema_encoding": schema.encoding if schema else None,
                "messages": 0,
            })
            t["messages"] += 1
            if channel.message_encoding == "protobuf":
                msg = CLASSES[schema.name].FromString(message.data)
                if channel.topic == "/tf":
                    kids = {x.child_frame_id for x in msg.transforms}
                    link_msgs += "l_sole" in kids
                    kinect_msgs += "kinect" in kids
                    stamp = msg.transforms[0].timestamp
                    assert stamp.seconds * 10**9 + stamp.nanos == message.log_time
                elif channel.topic == "/scene/skeleton":
                    skeleton_spheres += sum(len(e.spheres) for e in msg.entities)
                elif channel.topic == "/pose/robot/truth":
                    truth_xy.append((msg.pose.position.x, msg.pose.position.y))
            else:
                json.loads(message.data)
    print(json.dumps({
        "topics": topics,
        "link_messages": link_msgs,
        "kinect_messages": kinect_msgs,
        "skeleton_spheres": skeleton_spheres,
        "first_truth_xy": truth_xy[0] if truth_xy else None,
    }))


if __name__ == "__main__":
    main(sys.argv[1])
