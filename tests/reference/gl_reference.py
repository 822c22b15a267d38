"""The reference picture: a scanshade Scene drawn by OpenGL itself (Mesa's OSMesa, llvmpipe).

scanshade promises OpenGL 1.x fixed-function pictures, so the strongest
check is to ask OpenGL for the same picture. This module draws a loaded
Scene with OpenGL's own state machine: glOrtho / gluPerspective, gluLookAt,
glTranslate / glRotate / glScale, glLight, glLightModel, glMaterial,
glShadeModel, glFrontFace, glCullFace. Only the triangles are shared: both
renderers draw the arrays of scanshade.assets.object_mesh, so the
comparison tests transforms, lighting, interpolation and rasterization, not
the tessellation of the built-in primitives.

Two of scanshade's modes have no fixed-function counterpart: per-pixel
`phong` shading and the `specular = "phong"` reflection-vector highlight.
For those a small GLSL 1.20 program reads the same built-in light, material
and light-model state and evaluates the contract's equation, per vertex or
per pixel.

The context renders into a float RGBA buffer, so the comparison sees
OpenGL's colors before 8-bit quantization; alpha is cleared to 0 and every
drawn fragment writes 1, which makes alpha the coverage mask.

PYOPENGL_PLATFORM must say "osmesa" before OpenGL is first imported, so
this module sets it at import time and imports OpenGL lazily: importing
it never fails, and ``unavailable()`` says what is missing.
"""

from __future__ import annotations

import os
import sys

import numpy as np

# PyOpenGL picks its platform once, when it is first imported. OSMesa where
# it is installed (Mesa 25.1 removed it); else an EGL surfaceless context
# (libegl-mesa0) drawing into a framebuffer object: the same llvmpipe.
# SCANSHADE_GL_PLATFORM=osmesa|egl chooses explicitly.
def _choose_platform() -> str:
    import ctypes.util

    chosen = os.environ.get("SCANSHADE_GL_PLATFORM")
    if chosen in ("osmesa", "egl"):
        return chosen
    return "osmesa" if ctypes.util.find_library("OSMesa") else "egl"


PLATFORM = _choose_platform()
_imported_elsewhere = "OpenGL" in sys.modules and os.environ.get("PYOPENGL_PLATFORM") != PLATFORM
os.environ["PYOPENGL_PLATFORM"] = PLATFORM

INSTALL_HINT = ("apt-get install libosmesa6 libglu1-mesa (or libegl-mesa0 libglu1-mesa), "
                "then pip install -e '.[reference]'")

_gl = None          # (GL, GLU, osmesa or None) once imported
_problem = None     # why OpenGL cannot be used here, once known
_EGL_PLATFORM_SURFACELESS_MESA = 0x31DD
_EGL_CONTEXT_OPENGL_PROFILE_MASK = 0x30FD
_EGL_CONTEXT_OPENGL_COMPATIBILITY_PROFILE_BIT = 0x2


def _load():
    """Import PyOpenGL on OSMesa or EGL, or remember why it is absent.

    Only a missing piece (PyOpenGL, libOSMesa or libEGL, libGLU) is a reason
    to skip; a library that is there but fails to render is a failure,
    raised where the context is made.
    """
    global _gl, _problem
    if _gl is not None or _problem is not None:
        return
    if _imported_elsewhere:
        _problem = f"PyOpenGL was imported before PYOPENGL_PLATFORM was set to {PLATFORM}"
        return
    try:
        from OpenGL import GL, GLU
        if PLATFORM == "osmesa":
            from OpenGL import osmesa
        else:
            from OpenGL import EGL  # noqa: F401
            osmesa = None
    except Exception as error:  # ImportError, or PyOpenGL failing to find its library
        _problem = f"PyOpenGL with {PLATFORM} is not usable ({type(error).__name__}: {error})"
        return
    # PyOpenGL's functions are false when their library is absent.
    if not GLU.gluLookAt:
        _problem = "libGLU is missing"
        return
    _gl = (GL, GLU, osmesa)


class _Context:
    """A current OpenGL context drawing into a float RGBA buffer of width x height, with depth;
    with samples > 1 a multisample framebuffer object, resolved by glBlitFramebuffer when read."""

    def __init__(self, width, height, samples=1):
        self.width, self.height, self.samples = width, height, samples
        self.fbos = []

    def __enter__(self):
        GL, _, osmesa = _gl
        if osmesa is not None:
            self.buffer = np.zeros((self.height, self.width, 4), np.float32)
            self.ctx = osmesa.OSMesaCreateContextExt(osmesa.OSMESA_RGBA, 24, 0, 0, None)
            if not self.ctx:
                raise RuntimeError("OSMesaCreateContextExt failed")
            if not osmesa.OSMesaMakeCurrent(self.ctx, self.buffer, GL.GL_FLOAT, self.width, self.height):
                osmesa.OSMesaDestroyContext(self.ctx)
                raise RuntimeError("OSMesaMakeCurrent failed")
        else:
            self._egl_current()
        if osmesa is None or self.samples > 1:
            self.resolved = self._framebuffer(GL, 1)
            if self.samples > 1:
                most = int(GL.glGetIntegerv(GL.GL_MAX_SAMPLES))
                if most < self.samples:
                    raise RuntimeError(f"this OpenGL offers {most} samples at most, not {self.samples}")
                self._framebuffer(GL, self.samples)
        return self

    def read(self):
        """The picture as float RGBA, window rows: the multisample framebuffer resolved first."""
        GL = _gl[0]
        if self.samples > 1:
            GL.glBindFramebuffer(GL.GL_READ_FRAMEBUFFER, self.fbos[-1])
            GL.glBindFramebuffer(GL.GL_DRAW_FRAMEBUFFER, self.resolved)
            GL.glBlitFramebuffer(0, 0, self.width, self.height, 0, 0, self.width, self.height,
                                 GL.GL_COLOR_BUFFER_BIT, GL.GL_NEAREST)
            GL.glBindFramebuffer(GL.GL_READ_FRAMEBUFFER, self.resolved)
        pixels = GL.glReadPixels(0, 0, self.width, self.height, GL.GL_RGBA, GL.GL_FLOAT)
        return np.asarray(pixels, dtype=np.float32).reshape(self.height, self.width, 4)

    def _egl_current(self):
        import ctypes

        from OpenGL import EGL
        from OpenGL.EGL.EXT.platform_base import eglGetPlatformDisplayEXT

        self.display = eglGetPlatformDisplayEXT(_EGL_PLATFORM_SURFACELESS_MESA, None, None)
        major, minor = EGL.EGLint(), EGL.EGLint()
        if not EGL.eglInitialize(self.display, ctypes.pointer(major), ctypes.pointer(minor)):
            raise RuntimeError("eglInitialize failed on the surfaceless platform")
        EGL.eglBindAPI(EGL.EGL_OPENGL_API)
        wanted = (EGL.EGLint * 5)(EGL.EGL_SURFACE_TYPE, EGL.EGL_PBUFFER_BIT,
                                  EGL.EGL_RENDERABLE_TYPE, EGL.EGL_OPENGL_BIT, EGL.EGL_NONE)
        config, count = EGL.EGLConfig(), EGL.EGLint()
        if not EGL.eglChooseConfig(self.display, wanted, ctypes.pointer(config), 1, ctypes.pointer(count)) \
                or count.value < 1:
            raise RuntimeError("no EGL config for desktop OpenGL")
        profile = (EGL.EGLint * 3)(_EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                   _EGL_CONTEXT_OPENGL_COMPATIBILITY_PROFILE_BIT, EGL.EGL_NONE)
        self.ctx = EGL.eglCreateContext(self.display, config, EGL.EGL_NO_CONTEXT, profile)
        if not self.ctx or not EGL.eglMakeCurrent(self.display, EGL.EGL_NO_SURFACE, EGL.EGL_NO_SURFACE, self.ctx):
            raise RuntimeError("no current EGL compatibility-profile context")

    def _framebuffer(self, GL, samples):
        """A framebuffer object with a float color and a depth buffer (of `samples` samples), bound."""
        fbo = GL.glGenFramebuffers(1)
        self.fbos.append(fbo)
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, fbo)
        renderbuffers = GL.glGenRenderbuffers(2)
        self.renderbuffers = [*getattr(self, "renderbuffers", []), *renderbuffers]
        for rb, storage, attachment in zip(renderbuffers, (GL.GL_RGBA32F, GL.GL_DEPTH_COMPONENT24),
                                           (GL.GL_COLOR_ATTACHMENT0, GL.GL_DEPTH_ATTACHMENT)):
            GL.glBindRenderbuffer(GL.GL_RENDERBUFFER, rb)
            if samples > 1:
                GL.glRenderbufferStorageMultisample(GL.GL_RENDERBUFFER, samples, storage, self.width, self.height)
            else:
                GL.glRenderbufferStorage(GL.GL_RENDERBUFFER, storage, self.width, self.height)
            GL.glFramebufferRenderbuffer(GL.GL_FRAMEBUFFER, attachment, GL.GL_RENDERBUFFER, rb)
        if GL.glCheckFramebufferStatus(GL.GL_FRAMEBUFFER) != GL.GL_FRAMEBUFFER_COMPLETE:
            raise RuntimeError("the framebuffer object is incomplete")
        return fbo

    def __exit__(self, *exc):
        GL, _, osmesa = _gl
        if self.fbos:
            GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, 0)
            GL.glDeleteRenderbuffers(len(self.renderbuffers), self.renderbuffers)
            GL.glDeleteFramebuffers(len(self.fbos), self.fbos)
        if osmesa is not None:
            osmesa.OSMesaDestroyContext(self.ctx)
            return False
        from OpenGL import EGL

        EGL.eglMakeCurrent(self.display, EGL.EGL_NO_SURFACE, EGL.EGL_NO_SURFACE, EGL.EGL_NO_CONTEXT)
        EGL.eglDestroyContext(self.display, self.ctx)
        return False


def unavailable() -> str | None:
    """None when OpenGL through OSMesa works here, else the reason it does not."""
    _load()
    return _problem


# --- the GLSL program for what fixed-function OpenGL cannot do -------------

# The contract's equation, written against the built-in state that
# glLight / glMaterial / glLightModel set, so both paths share one set of
# state calls. GLSL exposes neither GL_LIGHT_MODEL_LOCAL_VIEWER nor
# GL_LIGHT_MODEL_TWO_SIDE, so those come in as uniforms.
_SHADE = """
uniform int n_lights;
uniform bool local_viewer;
uniform bool phong_specular;
uniform bool use_vertex_color;
uniform bool two_side;
uniform bool per_pixel;

// The contract's x^0 = 1 for every x >= 0; GLSL leaves pow(0, y) undefined.
float power(float x, float f)
{
    if (f == 0.0)
        return 1.0;
    return x > 0.0 ? pow(x, f) : 0.0;
}

vec3 shade(vec3 n, vec3 p, bool back, vec3 vertex_color)
{
    vec3 emission = back ? gl_BackMaterial.emission.rgb : gl_FrontMaterial.emission.rgb;
    vec3 rho_a = back ? gl_BackMaterial.ambient.rgb : gl_FrontMaterial.ambient.rgb;
    vec3 rho_d = back ? gl_BackMaterial.diffuse.rgb : gl_FrontMaterial.diffuse.rgb;
    vec3 rho_s = back ? gl_BackMaterial.specular.rgb : gl_FrontMaterial.specular.rgb;
    float f = back ? gl_BackMaterial.shininess : gl_FrontMaterial.shininess;
    if (use_vertex_color) {
        rho_a = vertex_color;
        rho_d = vertex_color;
    }
    vec3 c = emission + gl_LightModel.ambient.rgb * rho_a;
    vec3 v = vec3(0.0, 0.0, 1.0);
    if (local_viewer && length(p) > 0.0)
        v = -normalize(p);
    for (int i = 0; i < 8; ++i) {
        if (i >= n_lights)
            break;
        vec4 position = gl_LightSource[i].position;
        vec3 s;
        float atten = 1.0;
        if (position.w == 0.0) {
            s = normalize(position.xyz);
        } else {
            vec3 d = position.xyz / position.w - p;
            float dist = length(d);
            s = dist > 0.0 ? d / dist : vec3(0.0);
            atten = 1.0 / (gl_LightSource[i].constantAttenuation
                           + gl_LightSource[i].linearAttenuation * dist
                           + gl_LightSource[i].quadraticAttenuation * dist * dist);
        }
        float spot = 1.0;
        if (gl_LightSource[i].spotCutoff != 180.0) {
            float cosine = dot(-s, normalize(gl_LightSource[i].spotDirection));
            spot = cosine >= gl_LightSource[i].spotCosCutoff ? power(max(cosine, 0.0),
                                                                     gl_LightSource[i].spotExponent)
                                                             : 0.0;
        }
        if (spot == 0.0)
            continue;
        float n_dot_s = dot(n, s);
        float highlight = 0.0;
        if (n_dot_s > 0.0) {
            float cosine;
            if (phong_specular) {
                cosine = dot(2.0 * n_dot_s * n - s, v);
            } else {
                vec3 h = s + v;
                cosine = length(h) > 0.0 ? dot(n, normalize(h)) : 0.0;
            }
            highlight = power(max(cosine, 0.0), f);
        }
        c += atten * spot * (gl_LightSource[i].ambient.rgb * rho_a
                             + gl_LightSource[i].diffuse.rgb * rho_d * max(n_dot_s, 0.0)
                             + gl_LightSource[i].specular.rgb * rho_s * highlight);
    }
    return clamp(c, 0.0, 1.0);
}
"""

_VERTEX = """#version 120
varying vec3 eye_normal;
varying vec3 eye_position;
varying vec3 vertex_color;
""" + _SHADE + """
void main()
{
    vec4 p = gl_ModelViewMatrix * gl_Vertex;
    eye_position = p.xyz / p.w;
    eye_normal = normalize(gl_NormalMatrix * gl_Normal);   // GL_NORMALIZE
    vertex_color = gl_Color.rgb;
    if (per_pixel) {
        gl_FrontColor = vec4(1.0);
        gl_BackColor = vec4(1.0);
    } else {
        // Lit per vertex: Gouraud, or GL_FLAT's provoking vertex.
        gl_FrontColor = vec4(shade(eye_normal, eye_position, false, gl_Color.rgb), 1.0);
        gl_BackColor = two_side ? vec4(shade(-eye_normal, eye_position, true, gl_Color.rgb), 1.0)
                                : gl_FrontColor;
    }
    gl_Position = ftransform();   // the very positions fixed-function OpenGL computes
}
"""

_FRAGMENT = """#version 120
varying vec3 eye_normal;
varying vec3 eye_position;
varying vec3 vertex_color;
""" + _SHADE + """
void main()
{
    if (per_pixel) {
        // The interpolated normal, renormalized; a back face lit two-sided turns it around.
        bool back = two_side && !gl_FrontFacing;
        vec3 n = normalize(eye_normal);
        gl_FragColor = vec4(shade(back ? -n : n, eye_position, back, vertex_color), 1.0);
    } else {
        gl_FragColor = vec4(gl_Color.rgb, 1.0);
    }
}
"""


def _compile(GL, kind, source):
    shader = GL.glCreateShader(kind)
    GL.glShaderSource(shader, source)
    GL.glCompileShader(shader)
    if not GL.glGetShaderiv(shader, GL.GL_COMPILE_STATUS):
        log = GL.glGetShaderInfoLog(shader)
        raise RuntimeError(f"the reference GLSL shader does not compile: {log!r}")
    return shader


def _program(GL):
    version = GL.glGetString(GL.GL_SHADING_LANGUAGE_VERSION).decode().split()[0]
    if tuple(int(x) for x in version.split(".")[:2]) < (1, 20):
        raise RuntimeError(f"this OpenGL supports GLSL {version} only; the reference needs 1.20")
    program = GL.glCreateProgram()
    GL.glAttachShader(program, _compile(GL, GL.GL_VERTEX_SHADER, _VERTEX))
    GL.glAttachShader(program, _compile(GL, GL.GL_FRAGMENT_SHADER, _FRAGMENT))
    GL.glLinkProgram(program)
    if not GL.glGetProgramiv(program, GL.GL_LINK_STATUS):
        raise RuntimeError(f"the reference GLSL program does not link: {GL.glGetProgramInfoLog(program)!r}")
    return program


# --- state ----------------------------------------------------------------

def _rgba(rgb, alpha=1.0):
    return (*[float(x) for x in rgb[:3]], float(alpha))


def _set_light(GL, index, light):
    lid = GL.GL_LIGHT0 + index
    GL.glEnable(lid)
    GL.glLightfv(lid, GL.GL_AMBIENT, _rgba(light.ambient))
    GL.glLightfv(lid, GL.GL_DIFFUSE, _rgba(light.diffuse))
    GL.glLightfv(lid, GL.GL_SPECULAR, _rgba(light.specular))
    # GL_POSITION and GL_SPOT_DIRECTION go through the modelview current now.
    GL.glLightfv(lid, GL.GL_POSITION, [float(x) for x in light.position])
    GL.glLightfv(lid, GL.GL_SPOT_DIRECTION, [float(x) for x in light.spot_direction])
    GL.glLightf(lid, GL.GL_SPOT_CUTOFF, float(light.spot_cutoff))
    GL.glLightf(lid, GL.GL_SPOT_EXPONENT, float(light.spot_exponent))
    kc, kl, kq = (float(x) for x in light.attenuation)
    GL.glLightf(lid, GL.GL_CONSTANT_ATTENUATION, kc)
    GL.glLightf(lid, GL.GL_LINEAR_ATTENUATION, kl)
    GL.glLightf(lid, GL.GL_QUADRATIC_ATTENUATION, kq)


def _set_material(GL, face, material):
    GL.glMaterialfv(face, GL.GL_AMBIENT, _rgba(material.ambient))
    GL.glMaterialfv(face, GL.GL_DIFFUSE, _rgba(material.diffuse, material.alpha))
    GL.glMaterialfv(face, GL.GL_SPECULAR, _rgba(material.specular))
    GL.glMaterialfv(face, GL.GL_EMISSION, _rgba(material.emission))
    GL.glMaterialf(face, GL.GL_SHININESS, float(material.shininess))


def _model_transform(GL, obj):
    """The contract's M = T * Rz * Ry * Rx * S, built by OpenGL's own matrix calls."""
    GL.glTranslated(*[float(x) for x in obj.translate])
    GL.glRotated(float(obj.rotate[2]), 0.0, 0.0, 1.0)
    GL.glRotated(float(obj.rotate[1]), 0.0, 1.0, 0.0)
    GL.glRotated(float(obj.rotate[0]), 1.0, 0.0, 0.0)
    GL.glScaled(*[float(x) for x in np.broadcast_to(np.asarray(obj.scale, dtype=np.float64), (3,))])


def _draw_arrays(GL, positions, normals, colors, faces):
    """One glDrawElements over the mesh's own arrays; the arrays must outlive the call."""
    GL.glEnableClientState(GL.GL_VERTEX_ARRAY)
    GL.glVertexPointer(3, GL.GL_DOUBLE, 0, positions)
    GL.glEnableClientState(GL.GL_NORMAL_ARRAY)
    GL.glNormalPointer(GL.GL_DOUBLE, 0, normals)
    if colors is not None:
        GL.glEnableClientState(GL.GL_COLOR_ARRAY)
        GL.glColorPointer(3, GL.GL_DOUBLE, 0, colors)
    GL.glDrawElements(GL.GL_TRIANGLES, faces.size, GL.GL_UNSIGNED_INT, faces)
    GL.glDisableClientState(GL.GL_COLOR_ARRAY)
    GL.glDisableClientState(GL.GL_NORMAL_ARRAY)
    GL.glDisableClientState(GL.GL_VERTEX_ARRAY)


def _mesh_arrays(obj, index, scene):
    from scanshade.assets import object_mesh

    mesh = object_mesh(obj, index, scene)
    # Own contiguous copies: the pipeline may share its (read-only) arrays, and
    # OpenGL reads these through raw pointers until glDrawElements returns.
    positions = np.array(mesh.positions, dtype=np.float64, order="C")
    normals = np.array(mesh.normals, dtype=np.float64, order="C")
    faces = np.array(mesh.faces, dtype=np.uint32, order="C")
    colors = None
    if obj.vertex_colors and mesh.colors is not None:
        colors = np.array(mesh.colors[:, :3], dtype=np.float64, order="C")
    return positions, normals, colors, faces


def uses_glsl(scene) -> bool:
    """Whether the scene needs the GLSL program: per-pixel lighting or the reflection-vector highlight."""
    return scene.render.shading == "phong" or scene.render.specular == "phong"


SUPPORTED_SHADING = ("unlit", "flat", "gouraud", "phong", "wireframe", "hidden-line")


def render_gl(scene, *, glsl: bool | None = None):
    """Draw ``scene`` with OpenGL through OSMesa.

    Returns (rgb, covered): rgb a (height, width, 3) float32 array and
    covered a (height, width) bool array, both in image order (row 0 at the
    top), as scanshade.render returns its frame. With [render] samples > 1
    the scene is drawn into a multisample framebuffer object of that many
    samples (glRenderbufferStorageMultisample, GL_RGBA32F, cleared to alpha
    0), resolved by glBlitFramebuffer, and covered is the resolved alpha:
    the fraction of each pixel's samples drawn. ``glsl`` forces the GLSL
    program (True) or fixed-function lighting (False); by default the
    program is used only where fixed-function OpenGL has no counterpart.
    """
    _load()
    if _problem is not None:
        raise RuntimeError(f"{_problem}; {INSTALL_HINT}")
    GL, GLU, _ = _gl
    r, cam, lm = scene.render, scene.camera, scene.light_model
    if r.shading not in SUPPORTED_SHADING:
        raise ValueError(f"the OpenGL reference draws {SUPPORTED_SHADING}, not {r.shading!r}")
    if r.shading == "flat" and r.flat_at != "provoking_vertex":
        raise ValueError("GL_FLAT lights the provoking vertex; flat_at = 'centroid' has no counterpart")
    if r.interpolation != "perspective":
        raise ValueError("OpenGL interpolates perspective-correctly; interpolation = 'screen' has no counterpart")
    use_glsl = uses_glsl(scene) if glsl is None else glsl
    if r.shading == "phong" and not use_glsl:
        raise ValueError("per-pixel phong shading needs the GLSL program")
    meshes = [_mesh_arrays(obj, i, scene) for i, obj in enumerate(scene.objects)]

    width, height = r.width, r.height
    with _Context(width, height, r.samples) as context:
        GL.glViewport(0, 0, width, height)
        GL.glClearColor(*[float(x) for x in r.background], 0.0)   # alpha 0: not covered
        GL.glClearDepth(1.0)
        GL.glClear(GL.GL_COLOR_BUFFER_BIT | GL.GL_DEPTH_BUFFER_BIT)
        GL.glEnable(GL.GL_DEPTH_TEST)
        GL.glDepthFunc(GL.GL_LESS)
        GL.glDisable(GL.GL_DITHER)   # no dithering of the float values
        if r.cull == "none":
            GL.glDisable(GL.GL_CULL_FACE)
        else:
            GL.glEnable(GL.GL_CULL_FACE)
            GL.glCullFace(GL.GL_BACK if r.cull == "back" else GL.GL_FRONT)

        GL.glMatrixMode(GL.GL_PROJECTION)
        GL.glLoadIdentity()
        if cam.projection == "ortho":
            GL.glOrtho(*[float(x) for x in cam.ortho], float(cam.near), float(cam.far))
        else:
            GLU.gluPerspective(float(cam.fov_y), width / height, float(cam.near), float(cam.far))

        GL.glMatrixMode(GL.GL_MODELVIEW)
        GL.glLoadIdentity()
        lit = r.shading not in ("unlit", "wireframe", "hidden-line")
        if lit:
            # Eye-space lights are set before gluLookAt, world-space ones after it:
            # GL_POSITION and GL_SPOT_DIRECTION take the modelview of the moment.
            for i, light in enumerate(scene.lights):
                if light.space == "eye":
                    _set_light(GL, i, light)
        GLU.gluLookAt(*[float(x) for x in (*cam.eye, *cam.target, *cam.up)])
        if lit:
            for i, light in enumerate(scene.lights):
                if light.space == "world":
                    _set_light(GL, i, light)
            GL.glLightModelfv(GL.GL_LIGHT_MODEL_AMBIENT, _rgba(lm.ambient))
            GL.glLightModeli(GL.GL_LIGHT_MODEL_LOCAL_VIEWER, int(bool(lm.local_viewer)))
            GL.glLightModeli(GL.GL_LIGHT_MODEL_TWO_SIDE, int(bool(lm.two_side)))
            GL.glEnable(GL.GL_NORMALIZE)
        GL.glShadeModel(GL.GL_SMOOTH if r.shading in ("gouraud", "phong") else GL.GL_FLAT)

        program = None
        if lit and use_glsl:
            program = _program(GL)
            GL.glUseProgram(program)

            def uniform(name, value):
                GL.glUniform1i(GL.glGetUniformLocation(program, name), int(value))

            uniform("n_lights", len(scene.lights))
            uniform("local_viewer", lm.local_viewer)
            uniform("phong_specular", r.specular == "phong")
            uniform("two_side", lm.two_side)
            uniform("per_pixel", r.shading == "phong")
            if lm.two_side:
                GL.glEnable(GL.GL_VERTEX_PROGRAM_TWO_SIDE)
        elif lit:
            GL.glEnable(GL.GL_LIGHTING)

        for obj, (positions, normals, colors, faces) in zip(scene.objects, meshes):
            GL.glPushMatrix()
            _model_transform(GL, obj)
            GL.glFrontFace(GL.GL_CCW if obj.front_face == "ccw" else GL.GL_CW)
            back = obj.back_material if (lm.two_side and obj.back_material is not None) else obj.material
            if lit:
                _set_material(GL, GL.GL_FRONT, obj.material)
                _set_material(GL, GL.GL_BACK, back)
                if program is not None:
                    uniform("use_vertex_color", colors is not None)
                elif colors is not None:
                    GL.glColorMaterial(GL.GL_FRONT_AND_BACK, GL.GL_AMBIENT_AND_DIFFUSE)
                    GL.glEnable(GL.GL_COLOR_MATERIAL)
                _draw_arrays(GL, positions, normals, colors, faces)
                GL.glDisable(GL.GL_COLOR_MATERIAL)
            elif r.shading in ("wireframe", "hidden-line"):
                _draw_lines(GL, scene, positions, normals, faces)
            else:
                _draw_unlit(GL, scene, obj, back, positions, normals, colors, faces)
            GL.glPopMatrix()
        GL.glFinish()
        rgba = context.read()
        if program is not None:
            GL.glUseProgram(0)
            GL.glDeleteProgram(program)
    rgba = rgba[::-1]   # OpenGL's row 0 is the bottom one
    if r.samples > 1:   # the resolved alpha: the fraction of each pixel's samples drawn
        return np.ascontiguousarray(rgba[..., :3]), np.ascontiguousarray(rgba[..., 3])
    return np.ascontiguousarray(rgba[..., :3]), rgba[..., 3] > 0.5


def _draw_lines(GL, scene, positions, normals, faces):
    """The line modes: the triangles' edges in the line color (glPolygonMode GL_LINE); hidden-line
    first fills the faces in the background color, pushed back by glPolygonOffset(1, 1)."""
    r = scene.render
    if r.shading == "hidden-line":
        GL.glPolygonMode(GL.GL_FRONT_AND_BACK, GL.GL_FILL)
        GL.glEnable(GL.GL_POLYGON_OFFSET_FILL)
        GL.glPolygonOffset(1.0, 1.0)
        GL.glColor4f(*_rgba(r.background))
        _draw_arrays(GL, positions, normals, None, faces)
        GL.glDisable(GL.GL_POLYGON_OFFSET_FILL)
    else:
        GL.glDisable(GL.GL_DEPTH_TEST)
    GL.glPolygonMode(GL.GL_FRONT_AND_BACK, GL.GL_LINE)
    GL.glColor4f(*_rgba(r.line_color))
    _draw_arrays(GL, positions, normals, None, faces)
    GL.glPolygonMode(GL.GL_FRONT_AND_BACK, GL.GL_FILL)
    GL.glEnable(GL.GL_DEPTH_TEST)


def _draw_unlit(GL, scene, obj, back, positions, normals, colors, faces):
    """`unlit`: the face filled with its diffuse color, or its provoking vertex's color.

    With lighting off OpenGL has no back color to choose, yet a two-sided
    scene fills back faces with the back material's diffuse color. So the
    faces are lit after all, by nothing but an emission equal to that
    diffuse color: no lights, no global ambient, c = e exactly, front or
    back as OpenGL's own facing decides, in one pass in the mesh's order
    (two culled passes would change which of two faces at equal depth wins).
    """
    if colors is not None or not scene.light_model.two_side:
        GL.glColor4f(*_rgba(obj.material.diffuse))
        _draw_arrays(GL, positions, normals, colors, faces)
        return
    black = (0.0, 0.0, 0.0, 1.0)
    GL.glLightModelfv(GL.GL_LIGHT_MODEL_AMBIENT, black)
    GL.glLightModeli(GL.GL_LIGHT_MODEL_TWO_SIDE, 1)
    for face, material in ((GL.GL_FRONT, obj.material), (GL.GL_BACK, back)):
        for name in (GL.GL_AMBIENT, GL.GL_DIFFUSE, GL.GL_SPECULAR):
            GL.glMaterialfv(face, name, black)
        GL.glMaterialfv(face, GL.GL_EMISSION, _rgba(material.diffuse))
    GL.glEnable(GL.GL_LIGHTING)
    _draw_arrays(GL, positions, normals, None, faces)
    GL.glDisable(GL.GL_LIGHTING)
