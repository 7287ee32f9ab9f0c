"""Regenerate the pictures of docs/pictures.md (and docs/pictures.md itself).

    .venv/bin/python docs/make_pictures.py                       # default case set only
    .venv/bin/python docs/make_pictures.py --pcm path/to/pcm_legacy.mdb   # and case 1000232

For the default case set it draws, for the AEB with sensor set 1R1V, one case per crash cause
(the first case in case order, most frequent cause first) and, for the 2-stage system, the
first case of each of its causes; with ``--pcm`` also case 1000232 (the openPASS example) with
the AEB and the 2-stage system, plus its animated HTML page (and one for the default set).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import precrash
from precrash.report.case_page import write_case_page
from precrash.report.case_plot import save_figure, story_figure, story_of
from precrash.report.gallery import configuration_title, file_slug, representatives
from precrash.simulation import simulate_configurations
from precrash.vocabulary import cause_label

DOCS = Path(__file__).resolve().parent
IMG = DOCS / "img"
AEB = precrash.configure("aeb", "1R1V")
TWO_STAGE = precrash.configure("two-stage", "1R1V", v2x_ttc_s=2.0)
PCM_CASE = "1000232"


def draw(cases, case_id: str, config, name: str, page: bool = False) -> tuple[str, str]:
    """Write docs/img/NAME.png (and .html); return (markdown image line, headline)."""
    story = story_of(cases, case_id, config=config)
    save_figure(story_figure(story), IMG / f"{name}.png", dpi=100)
    line = f"![{story.headline}](img/{name}.png)"
    if page:
        write_case_page(story, IMG / f"{name}.html")
        line += f"\n\nThe animated page of this case: [img/{name}.html](img/{name}.html) (download it and open it in a browser; it works offline)."
    return line, story.headline


def default_section() -> list[str]:
    cases = precrash.load_cases("default")
    outcomes = simulate_configurations(cases, [AEB, TWO_STAGE])
    for stale in IMG.glob("default-*"):  # causes come and go with the default set
        stale.unlink()
    out = ["## The default case set: one case per crash cause", ""]
    for config in (AEB, TWO_STAGE):
        out += [f"### {configuration_title(config)}", ""]
        for number, (key, case_id, count) in enumerate(representatives(outcomes, config)):
            cause = cause_label(key)  # the outcome table stores keys; the pictures show labels
            name = f"default-{config.system}-{file_slug(cause)}"
            # one animated page as an example: the 2-stage system's most frequent cause
            line, headline = draw(cases, case_id, config, name, page=config is TWO_STAGE and number == 0)
            noun = "crash" if count == 1 else "crashes"
            out += [f"**{cause}** ({count} {noun} of {len(cases)} cases; drawn: case {case_id})", "", line, ""]
    return out


def pcm_section(path: str) -> list[str]:
    cases = precrash.load_cases(path, case_ids=[PCM_CASE])
    out = [f"## Case {PCM_CASE}: the openPASS example (left turn across the path, view obstruction)", ""]
    for config, page in ((AEB, False), (TWO_STAGE, True)):
        line, _ = draw(cases, PCM_CASE, config, f"{PCM_CASE}-{config.system}", page=page)
        out += [f"### {configuration_title(config)}", "", line, ""]
    return out


INTRO = """# Looking at a case

Every case and every result has a picture. Make one with

```
precrash show default SYN0005 --system aeb --out SYN0005.png     # or .svg
precrash show default SYN0005 --system aeb --out SYN0005.html    # animated page, works offline
```

(`show` takes the options of `simulate`: `--sensor-set`, `--v2x-ttc`, `--friction-known`,
`--no-tte`, `--set NAME=VALUE`), or in a notebook

```python
import precrash
precrash.plot_case("default", "SYN0005", system="aeb")          # a matplotlib Figure
```

## How to read a picture

- **Title**: the case and its crash cause ([model](model.md) section 5), or that the crash was avoided;
  below it the configuration, the outcome and, per stage, t\\* (the theoretical TTB threshold),
  the activation and the stage's cause with its flags.
- **Bird's-eye view**: the source's scenery where it has some (roadside dark, road markings grey,
  broken markings dashed, intended courses dotted), view obstructions (brown), the ego's path
  (blue, its recording dotted) and the opponent's (orange). Both footprints are drawn at each
  key moment in that moment's colour and number (ego solid, opponent dashed, the front edge
  thick): first detection by each sensor in use, each stage's t\\* and activation, impact or
  standstill. The line of sight from the onboard sensor to the opponent's point of recognition
  is drawn at each moment, dashed where an obstruction blocks it, with a red cross where it
  first meets the obstruction; while it is blocked, faint red rays every 0.25 s end where it
  meets the obstruction. The onboard sensor cone (green) and the V2X range (purple
  circle) are drawn at the first activation (without one: at the first t\\*); the legend names
  only what the fitted system has (no V2X range for the AEB alone, no cone for the V2X brake
  alone). Beside the overview, the same scene **zoomed on the conflict zone** (both footprints
  over the last second before the impact or standstill; the dashed box of the overview). Both
  views have a **scale bar** and an arrow **N** to +y of the case's frame (north where the
  source is geo-referenced).
- **Signals**: ego speed recorded and simulated (and the opponent's), commanded and achieved
  deceleration with μg, TTC and TTB per stage with the TTC thresholds, and one band per
  trigger condition showing when it held (the vertical line in the bands is t\\*). Dashed
  vertical lines mark the key moments.
- **The HTML page** plays both vehicles with the live sensor cone, V2X range and line of sight
  (green: visible, orange: clear but outside the cone or range, red: blocked); the slider, the
  arrow keys or a click on the signals jump to a time. Its view zooms with the wheel and pans by
  dragging; the scale bar and the arrow N follow the zoom.

Screenshots of a study report (the `paper` preset, 1366 px wide window) and of a case page it
links to, made by `python docs/make_screenshots.py results/paper` (headless Chromium):
[the report's first part](img/screenshots/report-top.png),
[its figures](img/screenshots/report-figures.png),
[a case page](img/screenshots/case-page.png).

![The paper study's report: overview, overall and cause tables](img/screenshots/report-top.png)

![A case page of the report](img/screenshots/case-page.png)

The pictures below are made by `python docs/make_pictures.py` (with `--pcm path/to/pcm_legacy.mdb`
for case 1000232).
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pcm", help="a PCM database holding case 1000232 (pcm_legacy.mdb)")
    args = parser.parse_args()
    IMG.mkdir(parents=True, exist_ok=True)
    sections = [INTRO]
    if args.pcm:
        sections.append("\n".join(pcm_section(args.pcm)))
    else:
        sections.append(f"## Case {PCM_CASE}\n\nNot drawn yet: run `python docs/make_pictures.py --pcm path/to/pcm_legacy.mdb` once the PCM reader is installed.\n")
    sections.append("\n".join(default_section()))
    (DOCS / "pictures.md").write_text("\n".join(sections).rstrip() + "\n", encoding="utf-8")
    print(f"wrote {DOCS / 'pictures.md'} and {len(list(IMG.glob('*')))} files in {IMG}")


if __name__ == "__main__":
    main()
