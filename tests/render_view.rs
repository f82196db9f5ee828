//! The observer's view: the Radiance HDR file's pixels read back (decoded here) equal the
//! engine's L at each pixel's ray, within the RGBE mantissa (1/256 relative).

use roadlux::api::dto::scheme::SchemeRequest;
use roadlux::api::service::{self, Catalog};
use roadlux::calc::{Control, luminance_at};
use roadlux::config::Limits;
use roadlux::render::{hdr, view};
use roadlux::scheme::State;

#[test]
fn hdr_pixels_are_the_engines_luminance_at_their_rays() {
    let path = format!(
        "{}/examples/two-lane-m-class.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let req: SchemeRequest = serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap();
    let limits = Limits::default();
    let p = service::prepare(&req, &Catalog::new(&limits), &limits).unwrap();
    let parts = service::compute(&p, &Control::none()).unwrap_or_else(|_| panic!());
    let spec = view::ViewSpec {
        area: "road".into(),
        observer: Some(0),
        width: 96,
        height: 54,
        fov_deg: 14.0,
    };
    let v = view::observer_view(&p.scheme, &parts.ev, &spec, &Control::none())
        .unwrap()
        .unwrap();
    let (_, _, cam) = view::camera(&p.scheme, &parts.ev, &spec).unwrap();
    let data = view::hdr(&v, &cam.radiance_view(&spec));
    let pic = hdr::read(&data).unwrap();
    assert_eq!((pic.width, pic.height), (96, 54));
    assert!(
        pic.header.contains("VIEW= -vtv -vp -60 3.75 1.5"),
        "{}",
        pic.header
    );

    // the camera by hand: eye at the observer, looking at the field centre line point
    let obs = parts.ev.carriageways[0].observers[0].observer;
    let f = &p.scheme.field;
    let dist = (f.x0 + f.x1()) / 2.0 - obs.x;
    let pitch = (obs.z / dist).atan();
    let th = (14f64.to_radians() / 2.0).tan();
    let tv = th * 54.0 / 96.0;
    let mut on_road = 0;
    for j in 0..54 {
        for i in 0..96 {
            let a = (2.0 * (i as f64 + 0.5) / 96.0 - 1.0) * th;
            let b = (1.0 - 2.0 * (j as f64 + 0.5) / 54.0) * tv;
            // forward (cos p, 0, −sin p), right (0, −1, 0), up (sin p, 0, cos p)
            let d = [
                pitch.cos() + b * pitch.sin(),
                -a,
                -pitch.sin() + b * pitch.cos(),
            ];
            let got = pic.luminance(i, j);
            if d[2] >= 0.0 {
                assert_eq!(got, 0.0, "sky at ({i}, {j})");
                continue;
            }
            let t = -obs.z / d[2];
            let (x, y) = (obs.x + t * d[0], obs.y + t * d[1]);
            if !(2.0..=9.0).contains(&y) || (x - obs.x) > view::MAX_DISTANCE_M {
                assert_eq!(got, 0.0, "off the carriageway at ({i}, {j}) y = {y}");
                continue;
            }
            let want = luminance_at(&p.scheme, x, y, &obs, State::Maintained);
            assert!(
                (got - want).abs() <= want / 128.0 + 1e-9,
                "({i}, {j}) at ({x:.2}, {y:.2}): hdr {got} engine {want}"
            );
            on_road += 1;
        }
    }
    assert!(on_road > 500, "{on_road} road pixels");
}
