"""The contour offsets a calibrated run ended its episodes with, level by level.

    python docs/diagnosis/contour_calibration_dev/offsets.py FOLDER [FOLDER ...]

FOLDER: a `robustness --factors mask_change --set calibrate_contour=true` results
folder. Prints, per level, the median (and quartiles) over its trials of the offset the
last push was planned with (a trial's contour_offset_mm, push by push), beside what the
shift did to the mask (2 px of 3.8 mm: a contour ~7.6 mm too far out is -7.6 mm here).
"""
import json
import pathlib
import statistics
import sys


def main(folders):
    for folder in map(pathlib.Path, folders):
        for path in sorted((folder / 'levels').glob('mask_change=*.json'), key=lambda p: float(p.stem.split('=')[1])):
            document = json.loads(path.read_text())
            finals = [t['contour_offset_mm'][-1] for t in document['trials'] if t.get('contour_offset_mm')]
            low, median, high = statistics.quantiles(finals, n=4)
            print(f"{folder.name} mask_change={document['level']:+g} px: final offset median {median:+.2f} mm "
                  f"(quartiles {low:+.2f} .. {high:+.2f}), {len(finals)} of {len(document['trials'])} trials pushed")


if __name__ == '__main__':
    main(sys.argv[1:])
