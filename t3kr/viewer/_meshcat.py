"""meshcat, imported without the deprecation warning of its server's pyzmq import."""

import warnings

with warnings.catch_warnings():
    # meshcat 0.3.2 imports zmq.eventloop.ioloop (for its server), deprecated since pyzmq 17.
    warnings.filterwarnings("ignore", message="zmq.eventloop.ioloop is deprecated", category=DeprecationWarning)
    import meshcat
    import meshcat.geometry as mg
    from meshcat.animation import Animation, AnimationClip, AnimationTrack
    from meshcat.commands import SetAnimation, SetObject, SetProperty, SetTransform
    from meshcat.path import Path as MeshcatPath

__all__ = [
    "Animation",
    "AnimationClip",
    "AnimationTrack",
    "MeshcatPath",
    "SetAnimation",
    "SetObject",
    "SetProperty",
    "SetTransform",
    "meshcat",
    "mg",
]
