# pvbatch script: ParaView's side of bench/paraview/compare.sh. Renders the volume with
# ParaView's GPU ray-cast mapper (its GLSL path; llvmpipe here) over an orbit at elevation 20
# and prints each frame's seconds as one JSON line. ParaView 5.11's proxies do not expose the
# mapper's sample distance: it takes its own (VTK's automatic one).
# usage: pvbatch pv_orbit.py VOLUME.nhdr SIZE SHADE(0|1) FRAMES
import json
import sys
import time

from paraview.simple import (ColorBy, GetActiveViewOrCreate, GetColorTransferFunction,
                             GetOpacityTransferFunction, NrrdReader, Render, Show)

path, size, shade, frames = sys.argv[1], int(sys.argv[2]), sys.argv[3] == "1", int(sys.argv[4])
reader = NrrdReader(FileName=path)
reader.UpdatePipeline()
array = reader.PointData.keys()[0]
view = GetActiveViewOrCreate("RenderView")
view.ViewSize = [size, size]
view.OrientationAxesVisibility = 0
display = Show(reader, view)
display.SetRepresentationType("Volume")
display.VolumeRenderingMode = "GPU Based"
ColorBy(display, ("POINTS", array))
colours = GetColorTransferFunction(array)
colours.RGBPoints = [0, 0.0, 0.0, 0.0, 255, 1.0, 1.0, 1.0]
opacity = GetOpacityTransferFunction(array)
opacity.Points = [0, 0.0, 0.5, 0.0, 255, 0.05, 0.5, 0.0]  # a ramp to 0.05, as vl3's scene
display.ScalarOpacityUnitDistance = 1.0  # opacity per voxel, as vl3's unit distance
display.Shade = 1 if shade else 0
view.ResetCamera()
camera = view.GetActiveCamera()
camera.Elevation(20)
Render(view)  # the first frame builds shaders and uploads the volume
seconds = []
for frame in range(frames):
    camera.Azimuth(360.0 / frames)
    start = time.perf_counter()
    Render(view)
    seconds.append(time.perf_counter() - start)
print(json.dumps({"tool": "paraview", "shade": shade, "seconds": seconds}))
