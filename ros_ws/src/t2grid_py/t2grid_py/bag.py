"""Read a t2grid bag without a ROS install: the MCAP file's own ros2msg schemas decode every
message (mcap + mcap-ros2-support)."""

from pathlib import Path


def mcap_file(bag):
    bag = Path(bag)
    if bag.is_file():
        return bag
    files = sorted(bag.glob("*.mcap"))
    if len(files) != 1:
        raise SystemExit(f"{bag}: expected a rosbag2 directory with one .mcap file, found {len(files)}")
    return files[0]


def read_topics(bag, topics):
    """{topic: [(t_s, message), ...]} for the wanted topics, t_s the log time (sim time)."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out = {t: [] for t in topics}
    with open(mcap_file(bag), "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, message, decoded in reader.iter_decoded_messages(topics=list(topics)):
            out[channel.topic].append((message.log_time * 1e-9, decoded))
    return out
