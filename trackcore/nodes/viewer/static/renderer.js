// WebGL2 drawing: instanced joints and bones, shaded meshes, lines (floor grid, FREE-node axes).

import { bone, sphere } from "./geometry.js";

const INSTANCED = `#version 300 es
layout(location = 0) in vec3 aPosition;
layout(location = 1) in vec3 aNormal;
layout(location = 2) in vec3 iStart;
layout(location = 3) in vec3 iEnd;
layout(location = 4) in float iRadius;
layout(location = 5) in vec3 iColor;
uniform mat4 uViewProjection;
uniform bool uBone;
out vec3 vNormal;
out vec3 vColor;
void main() {
  vec3 world;
  if (uBone) {
    vec3 d = iEnd - iStart;
    float len = max(length(d), 1e-6);
    vec3 y = d / len;
    vec3 x = normalize(cross(abs(y.y) < 0.99 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0), y));
    vec3 z = cross(x, y);
    world = iStart + x * aPosition.x * iRadius + y * aPosition.y * len + z * aPosition.z * iRadius;
    vNormal = normalize(x * aNormal.x / iRadius + y * aNormal.y / len + z * aNormal.z / iRadius);
  } else {
    world = iStart + aPosition * iRadius;
    vNormal = aNormal;
  }
  vColor = iColor;
  gl_Position = uViewProjection * vec4(world, 1.0);
}`;

const MESH = `#version 300 es
layout(location = 0) in vec3 aPosition;
layout(location = 1) in vec3 aNormal;
uniform mat4 uViewProjection;
uniform mat4 uModel;
uniform vec3 uColor;
out vec3 vNormal;
out vec3 vColor;
void main() {
  vNormal = mat3(uModel) * aNormal;
  vColor = uColor;
  gl_Position = uViewProjection * uModel * vec4(aPosition, 1.0);
}`;

const SHADED = `#version 300 es
precision highp float;
in vec3 vNormal;
in vec3 vColor;
uniform vec3 uLight;
out vec4 color;
void main() {
  vec3 n = normalize(vNormal);
  if (!gl_FrontFacing) n = -n;
  float diffuse = max(dot(n, uLight), 0.0);
  float sky = 0.5 + 0.5 * n.y;
  color = vec4(vColor * (0.3 + 0.6 * diffuse + 0.15 * sky), 1.0);
}`;

const LINES = `#version 300 es
layout(location = 0) in vec3 aPosition;
layout(location = 1) in vec3 aColor;
uniform mat4 uViewProjection;
out vec3 vColor;
void main() {
  vColor = aColor;
  gl_Position = uViewProjection * vec4(aPosition, 1.0);
}`;

const FLAT = `#version 300 es
precision highp float;
in vec3 vColor;
out vec4 color;
void main() { color = vec4(vColor, 1.0); }`;

function compile(gl, vertex, fragment) {
  const program = gl.createProgram();
  for (const [type, source] of [[gl.VERTEX_SHADER, vertex], [gl.FRAGMENT_SHADER, fragment]]) {
    const shader = gl.createShader(type);
    gl.shaderSource(shader, source);
    gl.compileShader(shader);
    if (!gl.getShaderParameter(shader, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(shader));
    gl.attachShader(program, shader);
  }
  gl.linkProgram(program);
  if (!gl.getProgramParameter(program, gl.LINK_STATUS)) throw new Error(gl.getProgramInfoLog(program));
  const uniforms = {};
  for (let i = 0; i < gl.getProgramParameter(program, gl.ACTIVE_UNIFORMS); i++) {
    const name = gl.getActiveUniform(program, i).name;
    uniforms[name] = gl.getUniformLocation(program, name);
  }
  return { program, uniforms };
}

/** Floats per instance: start (3), end (3), radius (1), colour (3). */
export const INSTANCE = 10;

export class Renderer {
  constructor(canvas) {
    const gl = canvas.getContext("webgl2", { antialias: false });
    if (!gl) throw new Error("WebGL2 is not available in this browser");
    this.gl = gl;
    this.canvas = canvas;
    this.instanced = compile(gl, INSTANCED, SHADED);
    this.mesh = compile(gl, MESH, SHADED);
    this.lines = compile(gl, LINES, FLAT);
    this.shapes = { sphere: this.shape(sphere()), bone: this.shape(bone()) };
    this.lineBuffer = gl.createBuffer();
    this.lineArray = gl.createVertexArray();
    gl.bindVertexArray(this.lineArray);
    gl.bindBuffer(gl.ARRAY_BUFFER, this.lineBuffer);
    gl.enableVertexAttribArray(0);
    gl.vertexAttribPointer(0, 3, gl.FLOAT, false, 24, 0);
    gl.enableVertexAttribArray(1);
    gl.vertexAttribPointer(1, 3, gl.FLOAT, false, 24, 12);
    gl.bindVertexArray(null);
  }

  /** A vertex array for a unit shape, with its own instance buffer. */
  shape(data) {
    const gl = this.gl;
    const array = gl.createVertexArray(), vertices = gl.createBuffer(), instances = gl.createBuffer();
    gl.bindVertexArray(array);
    gl.bindBuffer(gl.ARRAY_BUFFER, vertices);
    gl.bufferData(gl.ARRAY_BUFFER, data, gl.STATIC_DRAW);
    gl.enableVertexAttribArray(0);
    gl.vertexAttribPointer(0, 3, gl.FLOAT, false, 24, 0);
    gl.enableVertexAttribArray(1);
    gl.vertexAttribPointer(1, 3, gl.FLOAT, false, 24, 12);
    gl.bindBuffer(gl.ARRAY_BUFFER, instances);
    const layout = [[2, 3, 0], [3, 3, 12], [4, 1, 24], [5, 3, 28]];
    for (const [location, size, offset] of layout) {
      gl.enableVertexAttribArray(location);
      gl.vertexAttribPointer(location, size, gl.FLOAT, false, 4 * INSTANCE, offset);
      gl.vertexAttribDivisor(location, 1);
    }
    gl.bindVertexArray(null);
    return { array, instances, count: data.length / 6 };
  }

  /** A mesh on the GPU: faces (Uint32Array) and a vertex buffer updated with update(). */
  createMesh(faces, vertexCount) {
    const gl = this.gl;
    const array = gl.createVertexArray(), buffer = gl.createBuffer(), indices = gl.createBuffer();
    gl.bindVertexArray(array);
    gl.bindBuffer(gl.ARRAY_BUFFER, buffer);
    gl.bufferData(gl.ARRAY_BUFFER, vertexCount * 24, gl.DYNAMIC_DRAW);
    gl.enableVertexAttribArray(0);
    gl.vertexAttribPointer(0, 3, gl.FLOAT, false, 24, 0);
    gl.enableVertexAttribArray(1);
    gl.vertexAttribPointer(1, 3, gl.FLOAT, false, 24, 12);
    gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, indices);
    gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, faces, gl.STATIC_DRAW);
    gl.bindVertexArray(null);
    return { array, buffer, indices, count: faces.length, faces };
  }

  /** Upload positions (Float32Array of triples) with smooth normals computed from the faces. */
  updateMesh(mesh, positions) {
    const gl = this.gl;
    const count = positions.length / 3, faces = mesh.faces;
    if (!mesh.scratch || mesh.scratch.length !== 6 * count) mesh.scratch = new Float32Array(6 * count);
    const data = mesh.scratch.fill(0);
    for (let f = 0; f < faces.length; f += 3) {
      const a = 3 * faces[f], b = 3 * faces[f + 1], c = 3 * faces[f + 2];
      const ux = positions[b] - positions[a], uy = positions[b + 1] - positions[a + 1], uz = positions[b + 2] - positions[a + 2];
      const vx = positions[c] - positions[a], vy = positions[c + 1] - positions[a + 1], vz = positions[c + 2] - positions[a + 2];
      const nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
      for (const v of [a, b, c]) {
        data[2 * v + 3] += nx; data[2 * v + 4] += ny; data[2 * v + 5] += nz;
      }
    }
    for (let v = 0; v < count; v++) data.set(positions.subarray(3 * v, 3 * v + 3), 6 * v);
    gl.bindBuffer(gl.ARRAY_BUFFER, mesh.buffer);
    gl.bufferSubData(gl.ARRAY_BUFFER, 0, data);
  }

  resize() {
    const ratio = window.devicePixelRatio || 1;
    const width = Math.max(1, Math.round(this.canvas.clientWidth * ratio));
    const height = Math.max(1, Math.round(this.canvas.clientHeight * ratio));
    if (this.canvas.width !== width || this.canvas.height !== height) {
      this.canvas.width = width;
      this.canvas.height = height;
      return true;
    }
    return false;
  }

  /** Draw one picture: `scene` = {joints, bones (instance arrays), meshes [{mesh, model, color}], lines}. */
  draw(viewProjection, light, scene) {
    const gl = this.gl;
    gl.viewport(0, 0, this.canvas.width, this.canvas.height);
    gl.clearColor(0.105, 0.118, 0.137, 1);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    gl.enable(gl.DEPTH_TEST);

    gl.useProgram(this.lines.program);
    gl.uniformMatrix4fv(this.lines.uniforms.uViewProjection, false, viewProjection);
    gl.bindVertexArray(this.lineArray);
    gl.bindBuffer(gl.ARRAY_BUFFER, this.lineBuffer);
    gl.bufferData(gl.ARRAY_BUFFER, scene.lines, gl.STREAM_DRAW);
    gl.drawArrays(gl.LINES, 0, scene.lines.length / 6);

    const instanced = this.instanced;
    gl.useProgram(instanced.program);
    gl.uniformMatrix4fv(instanced.uniforms.uViewProjection, false, viewProjection);
    gl.uniform3fv(instanced.uniforms.uLight, light);
    for (const [name, data, isBone] of [["sphere", scene.joints, false], ["bone", scene.bones, true]]) {
      const count = data.length / INSTANCE;
      if (!count) continue;
      const shape = this.shapes[name];
      gl.uniform1i(instanced.uniforms.uBone, isBone ? 1 : 0);
      gl.bindVertexArray(shape.array);
      gl.bindBuffer(gl.ARRAY_BUFFER, shape.instances);
      gl.bufferData(gl.ARRAY_BUFFER, data, gl.STREAM_DRAW);
      gl.drawArraysInstanced(gl.TRIANGLES, 0, shape.count, count);
    }

    if (scene.meshes.length) {
      gl.useProgram(this.mesh.program);
      gl.uniformMatrix4fv(this.mesh.uniforms.uViewProjection, false, viewProjection);
      gl.uniform3fv(this.mesh.uniforms.uLight, light);
      for (const { mesh, model, color } of scene.meshes) {
        gl.uniformMatrix4fv(this.mesh.uniforms.uModel, false, model);
        gl.uniform3fv(this.mesh.uniforms.uColor, color);
        gl.bindVertexArray(mesh.array);
        gl.drawElements(gl.TRIANGLES, mesh.count, gl.UNSIGNED_INT, 0);
      }
    }
    gl.bindVertexArray(null);
  }
}
