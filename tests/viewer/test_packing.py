import numpy as np
import umsgpack

from t3kr.viewer._meshcat import Animation, AnimationClip, AnimationTrack, MeshcatPath, SetAnimation
from t3kr.viewer.packing import PackedTrack, pack_keys, packb


def _animation(track_type, n_frames, rng):
    frames = np.arange(n_frames) * 1.0 + rng.uniform(0, 1e-3)
    positions, quaternions = rng.normal(size=(n_frames, 3)), rng.normal(size=(n_frames, 4))
    packed, plain = Animation(default_framerate=30.0), Animation(default_framerate=30.0)
    for name in ("a", "b"):
        path = MeshcatPath(("meshcat", "t3kr", name))
        packed.clips[path] = AnimationClip(
            tracks={
                "position": track_type("position", "vector3", frames, positions),
                "quaternion": track_type("quaternion", "quaternion", frames, quaternions),
            },
            fps=30.0,
        )
        plain.clips[path] = AnimationClip(
            tracks={
                "position": AnimationTrack("position", "vector3", frames.tolist(), positions.tolist()),
                "quaternion": AnimationTrack("quaternion", "quaternion", frames.tolist(), quaternions.tolist()),
            },
            fps=30.0,
        )
    return packed, plain


def test_packed_animation_is_the_bytes_of_umsgpack():
    rng = np.random.default_rng(0)
    for n_frames in (1, 15, 16, 55):  # fixarray and array16 headers
        packed, plain = _animation(PackedTrack, n_frames, rng)
        expected = umsgpack.packb(SetAnimation(plain, play=True, repetitions=1).lower())
        assert packb(SetAnimation(packed, play=True, repetitions=1).lower()) == expected


def test_pack_keys_is_umsgpack_of_the_key_maps():
    rng = np.random.default_rng(1)
    for n_keys, width in ((7, 4), (70_000, 3)):  # an array32 header past 65,535 keys
        frames, values = rng.uniform(size=n_keys), rng.normal(size=(n_keys, width))
        keys = [{"time": t, "value": v} for t, v in zip(frames.tolist(), values.tolist(), strict=True)]
        assert pack_keys(frames, values) == umsgpack.packb(keys)
