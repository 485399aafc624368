"""Robot description files of the T3KR (`t3kr.urdf` and its loop closures), installed as `t3kr.description`."""
