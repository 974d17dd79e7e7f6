//! A minimal hand-written FFI to Embree 3 (checked against the 3.13.5
//! headers, `embree3/rtcore*.h`, built with `RTC_MAX_INSTANCE_LEVEL_COUNT 1`
//! and `RTC_MIN_WIDTH 0`, as Debian's `libembree-dev` is), plus a small safe
//! wrapper: one device, one scene holding one triangle mesh.

#![allow(non_camel_case_types, dead_code)]

use std::ffi::{c_char, c_int, c_uint, c_void, CString};

pub type RTCDevice = *mut c_void;
pub type RTCScene = *mut c_void;
pub type RTCGeometry = *mut c_void;

/// `RTC_INVALID_GEOMETRY_ID`.
pub const RTC_INVALID_GEOMETRY_ID: u32 = u32::MAX;

/* enum RTCGeometryType */
pub const RTC_GEOMETRY_TYPE_TRIANGLE: c_uint = 0;
/* enum RTCBufferType */
pub const RTC_BUFFER_TYPE_INDEX: c_uint = 0;
pub const RTC_BUFFER_TYPE_VERTEX: c_uint = 1;
/* enum RTCFormat */
pub const RTC_FORMAT_UINT3: c_uint = 0x5003;
pub const RTC_FORMAT_FLOAT3: c_uint = 0x9003;
/* enum RTCBuildQuality */
pub const RTC_BUILD_QUALITY_LOW: c_uint = 0;
pub const RTC_BUILD_QUALITY_MEDIUM: c_uint = 1;
pub const RTC_BUILD_QUALITY_HIGH: c_uint = 2;
/* enum RTCSceneFlags */
pub const RTC_SCENE_FLAG_NONE: c_uint = 0;
pub const RTC_SCENE_FLAG_COMPACT: c_uint = 1 << 1;
pub const RTC_SCENE_FLAG_ROBUST: c_uint = 1 << 2;
/* enum RTCIntersectContextFlags */
pub const RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT: c_uint = 0;
pub const RTC_INTERSECT_CONTEXT_FLAG_COHERENT: c_uint = 1;
/* enum RTCDeviceProperty */
pub const RTC_DEVICE_PROPERTY_VERSION: c_uint = 0;
pub const RTC_DEVICE_PROPERTY_NATIVE_RAY8_SUPPORTED: c_uint = 33;
pub const RTC_DEVICE_PROPERTY_BACKFACE_CULLING_ENABLED: c_uint = 65;
pub const RTC_DEVICE_PROPERTY_TASKING_SYSTEM: c_uint = 128;
/* enum RTCError */
pub const RTC_ERROR_NONE: c_uint = 0;

/// `struct RTCIntersectContext` (no `instStackSize`, no
/// `minWidthDistanceFactor` with one instance level and `RTC_MIN_WIDTH 0`).
#[repr(C)]
pub struct RTCIntersectContext {
    pub flags: c_uint,
    pub filter: *const c_void,
    pub inst_id: [c_uint; 1],
}

impl RTCIntersectContext {
    /// `rtcInitIntersectContext` (inline in the header), with the given flags.
    pub fn new(flags: c_uint) -> Self {
        RTCIntersectContext { flags, filter: std::ptr::null(), inst_id: [RTC_INVALID_GEOMETRY_ID] }
    }
}

#[repr(C, align(16))]
#[derive(Clone, Copy, Default)]
pub struct RTCRay {
    pub org_x: f32,
    pub org_y: f32,
    pub org_z: f32,
    pub tnear: f32,
    pub dir_x: f32,
    pub dir_y: f32,
    pub dir_z: f32,
    pub time: f32,
    pub tfar: f32,
    pub mask: c_uint,
    pub id: c_uint,
    pub flags: c_uint,
}

#[repr(C, align(16))]
#[derive(Clone, Copy, Default)]
pub struct RTCHit {
    pub ng_x: f32,
    pub ng_y: f32,
    pub ng_z: f32,
    pub u: f32,
    pub v: f32,
    pub prim_id: c_uint,
    pub geom_id: c_uint,
    pub inst_id: [c_uint; 1],
}

#[repr(C)]
#[derive(Clone, Copy, Default)]
pub struct RTCRayHit {
    pub ray: RTCRay,
    pub hit: RTCHit,
}

#[repr(C, align(32))]
#[derive(Clone, Copy, Default)]
pub struct RTCRay8 {
    pub org_x: [f32; 8],
    pub org_y: [f32; 8],
    pub org_z: [f32; 8],
    pub tnear: [f32; 8],
    pub dir_x: [f32; 8],
    pub dir_y: [f32; 8],
    pub dir_z: [f32; 8],
    pub time: [f32; 8],
    pub tfar: [f32; 8],
    pub mask: [c_uint; 8],
    pub id: [c_uint; 8],
    pub flags: [c_uint; 8],
}

#[repr(C, align(32))]
#[derive(Clone, Copy, Default)]
pub struct RTCHit8 {
    pub ng_x: [f32; 8],
    pub ng_y: [f32; 8],
    pub ng_z: [f32; 8],
    pub u: [f32; 8],
    pub v: [f32; 8],
    pub prim_id: [c_uint; 8],
    pub geom_id: [c_uint; 8],
    pub inst_id: [[c_uint; 8]; 1],
}

#[repr(C)]
#[derive(Clone, Copy, Default)]
pub struct RTCRayHit8 {
    pub ray: RTCRay8,
    pub hit: RTCHit8,
}

/// The valid mask of `rtcIntersect8`: −1 active, 0 inactive; aligned like the packet.
#[repr(C, align(32))]
#[derive(Clone, Copy, Default)]
pub struct Valid8(pub [c_int; 8]);

/// `struct RTCRay16`: the 16-wide packet (aligned to 64 bytes).
#[repr(C, align(64))]
#[derive(Clone, Copy)]
pub struct RTCRay16 {
    pub org_x: [f32; 16],
    pub org_y: [f32; 16],
    pub org_z: [f32; 16],
    pub tnear: [f32; 16],
    pub dir_x: [f32; 16],
    pub dir_y: [f32; 16],
    pub dir_z: [f32; 16],
    pub time: [f32; 16],
    pub tfar: [f32; 16],
    pub mask: [c_uint; 16],
    pub id: [c_uint; 16],
    pub flags: [c_uint; 16],
}

#[repr(C, align(64))]
#[derive(Clone, Copy)]
pub struct RTCHit16 {
    pub ng_x: [f32; 16],
    pub ng_y: [f32; 16],
    pub ng_z: [f32; 16],
    pub u: [f32; 16],
    pub v: [f32; 16],
    pub prim_id: [c_uint; 16],
    pub geom_id: [c_uint; 16],
    pub inst_id: [[c_uint; 16]; 1],
}

#[repr(C)]
#[derive(Clone, Copy)]
pub struct RTCRayHit16 {
    pub ray: RTCRay16,
    pub hit: RTCHit16,
}

impl Default for RTCRayHit16 {
    fn default() -> Self {
        // SAFETY: every field is a plain number array; all-zero is valid.
        unsafe { std::mem::zeroed() }
    }
}

/// The valid mask of `rtcIntersect16`: −1 active, 0 inactive.
#[repr(C, align(64))]
#[derive(Clone, Copy)]
pub struct Valid16(pub [c_int; 16]);

const _: () = {
    assert!(std::mem::size_of::<RTCRay16>() == 768);
    assert!(std::mem::size_of::<RTCHit16>() == 512);
    assert!(std::mem::size_of::<RTCRayHit16>() == 1280);
    assert!(std::mem::align_of::<RTCRayHit16>() == 64);
    assert!(std::mem::size_of::<RTCRay>() == 48);
    assert!(std::mem::size_of::<RTCHit>() == 32);
    assert!(std::mem::size_of::<RTCRayHit>() == 80);
    assert!(std::mem::align_of::<RTCRayHit>() == 16);
    assert!(std::mem::size_of::<RTCRay8>() == 384);
    assert!(std::mem::size_of::<RTCHit8>() == 256);
    assert!(std::mem::size_of::<RTCRayHit8>() == 640);
    assert!(std::mem::align_of::<RTCRayHit8>() == 32);
    assert!(std::mem::size_of::<RTCIntersectContext>() == 24);
};

extern "C" {
    pub fn rtcNewDevice(config: *const c_char) -> RTCDevice;
    pub fn rtcReleaseDevice(device: RTCDevice);
    pub fn rtcGetDeviceError(device: RTCDevice) -> c_uint;
    pub fn rtcGetDeviceProperty(device: RTCDevice, prop: c_uint) -> isize;

    pub fn rtcNewScene(device: RTCDevice) -> RTCScene;
    pub fn rtcReleaseScene(scene: RTCScene);
    pub fn rtcAttachGeometry(scene: RTCScene, geometry: RTCGeometry) -> c_uint;
    pub fn rtcSetSceneBuildQuality(scene: RTCScene, quality: c_uint);
    pub fn rtcSetSceneFlags(scene: RTCScene, flags: c_uint);
    pub fn rtcCommitScene(scene: RTCScene);

    pub fn rtcNewGeometry(device: RTCDevice, ty: c_uint) -> RTCGeometry;
    pub fn rtcReleaseGeometry(geometry: RTCGeometry);
    pub fn rtcCommitGeometry(geometry: RTCGeometry);
    pub fn rtcSetGeometryBuildQuality(geometry: RTCGeometry, quality: c_uint);
    pub fn rtcSetNewGeometryBuffer(
        geometry: RTCGeometry,
        ty: c_uint,
        slot: c_uint,
        format: c_uint,
        byte_stride: usize,
        item_count: usize,
    ) -> *mut c_void;

    pub fn rtcIntersect1(scene: RTCScene, context: *mut RTCIntersectContext, rayhit: *mut RTCRayHit);
    pub fn rtcOccluded1(scene: RTCScene, context: *mut RTCIntersectContext, ray: *mut RTCRay);
    pub fn rtcIntersect8(
        valid: *const c_int,
        scene: RTCScene,
        context: *mut RTCIntersectContext,
        rayhit: *mut RTCRayHit8,
    );
    pub fn rtcIntersect16(
        valid: *const c_int,
        scene: RTCScene,
        context: *mut RTCIntersectContext,
        rayhit: *mut RTCRayHit16,
    );
    pub fn rtcOccluded8(valid: *const c_int, scene: RTCScene, context: *mut RTCIntersectContext, ray: *mut RTCRay8);
}

/// An Embree device (released on drop).
pub struct Device(RTCDevice);

impl Device {
    pub fn new(config: &str) -> Result<Device, String> {
        let c = CString::new(config).map_err(|e| e.to_string())?;
        let d = unsafe { rtcNewDevice(c.as_ptr()) };
        if d.is_null() {
            return Err(format!("rtcNewDevice(\"{config}\") failed (error {})", unsafe {
                rtcGetDeviceError(std::ptr::null_mut())
            }));
        }
        Ok(Device(d))
    }

    pub fn property(&self, p: c_uint) -> isize {
        unsafe { rtcGetDeviceProperty(self.0, p) }
    }

    /// "3.13.5" from `RTC_DEVICE_PROPERTY_VERSION` (`major·10000 + minor·100 + patch`).
    pub fn version(&self) -> String {
        let v = self.property(RTC_DEVICE_PROPERTY_VERSION);
        format!("{}.{}.{}", v / 10000, (v / 100) % 100, v % 100)
    }

    fn check(&self, what: &str) -> Result<(), String> {
        let e = unsafe { rtcGetDeviceError(self.0) };
        if e == RTC_ERROR_NONE {
            Ok(())
        } else {
            Err(format!("Embree error {e} after {what}"))
        }
    }
}

impl Drop for Device {
    fn drop(&mut self) {
        unsafe { rtcReleaseDevice(self.0) }
    }
}

/// A committed scene of one triangle mesh; `primID` is the triangle's index
/// in the list it was built from.
pub struct Scene<'d> {
    scene: RTCScene,
    _device: &'d Device,
}

// Embree scenes may be traced from any thread once committed.
unsafe impl Send for Scene<'_> {}
unsafe impl Sync for Scene<'_> {}

impl<'d> Scene<'d> {
    /// Build from triangles (three vertices each, not shared).
    pub fn triangles(
        device: &'d Device,
        tris: &[[[f32; 3]; 3]],
        quality: c_uint,
        flags: c_uint,
    ) -> Result<Self, String> {
        unsafe {
            let geom = rtcNewGeometry(device.0, RTC_GEOMETRY_TYPE_TRIANGLE);
            device.check("rtcNewGeometry")?;
            let n = tris.len();
            let vb = rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 12, 3 * n) as *mut f32;
            let ib = rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 12, n) as *mut u32;
            device.check("rtcSetNewGeometryBuffer")?;
            if (vb.is_null() || ib.is_null()) && n > 0 {
                rtcReleaseGeometry(geom);
                return Err("rtcSetNewGeometryBuffer returned null".into());
            }
            if n > 0 {
                let verts = std::slice::from_raw_parts_mut(vb, 9 * n);
                let idx = std::slice::from_raw_parts_mut(ib, 3 * n);
                for (i, t) in tris.iter().enumerate() {
                    for k in 0..3 {
                        verts[9 * i + 3 * k..9 * i + 3 * k + 3].copy_from_slice(&t[k]);
                        idx[3 * i + k] = (3 * i + k) as u32;
                    }
                }
            }
            rtcSetGeometryBuildQuality(geom, quality);
            rtcCommitGeometry(geom);
            device.check("rtcCommitGeometry")?;
            let scene = rtcNewScene(device.0);
            device.check("rtcNewScene")?;
            rtcSetSceneBuildQuality(scene, quality);
            rtcSetSceneFlags(scene, flags);
            let id = rtcAttachGeometry(scene, geom);
            rtcReleaseGeometry(geom);
            let me = Scene { scene, _device: device };
            if id != 0 {
                return Err(format!("rtcAttachGeometry gave geomID {id}, expected 0"));
            }
            rtcCommitScene(scene);
            device.check("rtcCommitScene")?;
            Ok(me)
        }
    }

    #[inline(always)]
    pub fn intersect1(&self, ctx: &mut RTCIntersectContext, rh: &mut RTCRayHit) {
        unsafe { rtcIntersect1(self.scene, ctx, rh) }
    }

    /// `rtcOccluded1`: sets `ray.tfar` to −∞ when something blocks the ray.
    #[inline(always)]
    pub fn occluded1(&self, ctx: &mut RTCIntersectContext, ray: &mut RTCRay) {
        unsafe { rtcOccluded1(self.scene, ctx, ray) }
    }

    #[inline(always)]
    pub fn intersect8(&self, valid: &Valid8, ctx: &mut RTCIntersectContext, rh: &mut RTCRayHit8) {
        unsafe { rtcIntersect8(valid.0.as_ptr(), self.scene, ctx, rh) }
    }

    #[inline(always)]
    pub fn intersect16(&self, valid: &Valid16, ctx: &mut RTCIntersectContext, rh: &mut RTCRayHit16) {
        unsafe { rtcIntersect16(valid.0.as_ptr(), self.scene, ctx, rh) }
    }

    /// Any hit below `tfar`: Embree sets a blocked ray's `tfar` to −∞.
    #[inline(always)]
    pub fn occluded8(&self, valid: &Valid8, ctx: &mut RTCIntersectContext, ray: &mut RTCRay8) {
        unsafe { rtcOccluded8(valid.0.as_ptr(), self.scene, ctx, ray) }
    }
}

impl Drop for Scene<'_> {
    fn drop(&mut self) {
        unsafe { rtcReleaseScene(self.scene) }
    }
}

/// The tasking system Embree was built with (0 internal, 1 TBB, 2 PPL).
pub fn tasking_name(v: isize) -> &'static str {
    match v {
        0 => "internal",
        1 => "TBB",
        2 => "PPL",
        _ => "?",
    }
}
