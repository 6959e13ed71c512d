"""The robot loop off the simulator (issue 22, part 5): camera frames in, drive commands out.

``sources`` reads RGB frames (an image folder, a video file, an OpenCV capture: a webcam or
a stream URL), ``loop`` segments each one into our label image, measures it with the very
sensor a trial uses and hands the percept to any controller of the registry, stepping it
exactly as ``Simulation`` does, and ``drivers`` send the commands on (a log, a line
protocol over TCP or a serial port). ``record`` films a robot's view in a simulated trial,
so the loop can be checked against the simulation it came from. ``patchsort drive`` is the
command line. Optional libraries (OpenCV, pyserial, imageio-ffmpeg) are imported only by
the source or driver that needs them.
"""
